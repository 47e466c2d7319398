"""The package itself: what it exports, and the CPU check a distribution wheel makes."""

import importlib
import importlib.util
import platform

import numpy as np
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


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"), reason="x86-64 only")
def test_a_cpu_with_avx512_imports_the_wheels_x86_64_v4_module():
    v4 = V3 + ("avx512f", "avx512dq", "avx512cd", "avx512bw", "avx512vl")
    assert _cpu.module_name(v4, flags=set(v4), has_v4_module=True) == "._v4._native"
    # Without one of its features, without that module in the wheel, or in a source build
    # (no features listed), the baseline module.
    assert _cpu.module_name(v4, flags=set(v4) - {"avx512bw"}, has_v4_module=True) == "._native"
    assert _cpu.module_name(v4, flags=set(v4), has_v4_module=False) == "._native"
    assert _cpu.module_name((), flags=set(v4), has_v4_module=True) == "._native"
    # This package imported the module its own check names.
    assert st._native.__name__ == "spherical_traversal" + _cpu.module_name()


@pytest.mark.skipif(
    platform.system() != "Linux" or platform.machine() != "x86_64", reason="Linux on x86-64"
)
def test_the_flags_of_this_machine_are_read():
    # Every x86-64 CPU has SSE2; and the package imported, so this one passes its check.
    assert "sse2" in _cpu.cpu_flags()
    _cpu.check()


@pytest.mark.skipif(
    importlib.util.find_spec("spherical_traversal._v4") is None,
    reason="a wheel from python/build-wheel (with its x86-64-v4 build) is not installed",
)
def test_the_wheels_two_builds_give_the_same_results():
    builds = [importlib.import_module(f"spherical_traversal.{m}") for m in ("_native", "_v4._native")]
    if "avx512f" not in (_cpu.cpu_flags() or ()):
        pytest.skip("this CPU cannot run the x86-64-v4 build")
    rng = np.random.default_rng(7)
    n = 16
    field = rng.random((n, n, n))
    origins, directions = rng.uniform(-2, 2, (20000, 3)), rng.normal(size=(20000, 3))
    for convention, polar in (("seed", (0.0, 2 * np.pi, n)), ("physics", (0.0, np.pi, n))):
        grids = [
            b.SphericalGrid((0.1, 1.0, n), polar, (0.0, 2 * np.pi, n), (0.05, -0.02, 0.01),
                            convention)
            for b in builds
        ]
        for kernel in st.KERNELS:
            v3, v4 = (g.walk_many(origins, directions, kernel=kernel) for g in grids)
            assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(v3, v4)), kernel
            for integrator in ("sum", "max", "emission-absorption"):
                kwargs = dict(view=(1, -2, 0.5), size=(64, 48), kernel=kernel,
                              integrator=integrator)
                if integrator == "emission-absorption":
                    kwargs["absorption"] = field
                v3, v4 = (g.project(field, **kwargs) for g in grids)
                assert np.array_equal(v3, v4, equal_nan=True), (kernel, integrator)
