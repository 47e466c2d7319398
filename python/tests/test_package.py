"""The package itself: what it exports, and the CPU check a distribution wheel makes."""

import platform

import pytest

import spherical_traversal as st
from spherical_traversal import _cpu

V3 = ("avx", "avx2", "fma", "bmi1", "bmi2", "movbe", "f16c", "abm", "xsave")


def test_exports():
    assert set(st.__all__) <= set(dir(st))
    assert {"scalar", "f64x4", "f32x8", "f64x8", "f32x16", "auto"} <= set(st.KERNELS)


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"), reason="x86-64 only")
def test_a_cpu_without_the_wheels_features_gets_an_import_error():
    _cpu.check(V3, flags=set(V3))
    _cpu.check((), flags=set())
    with pytest.raises(ImportError, match="lacks avx2, fma.*from source"):
        _cpu.check(V3, flags=set(V3) - {"avx2", "fma"})


@pytest.mark.skipif(
    platform.system() != "Linux" or platform.machine() != "x86_64", reason="Linux on x86-64"
)
def test_the_flags_of_this_machine_are_read():
    # Every x86-64 CPU has SSE2; and the package imported, so this one passes its check.
    assert "sse2" in _cpu.cpu_flags()
    _cpu.check()
