"""The package itself: what it exports, and the choice of a distribution wheel's build."""

import ast
import importlib
import importlib.util
import inspect
import platform
from pathlib import Path

import numpy as np
import pytest

import spherical_traversal as st
from spherical_traversal import _cpu

V3 = ("avx", "avx2", "fma", "bmi1", "bmi2", "movbe", "f16c", "abm", "xsave")


def test_exports():
    assert set(st.__all__) <= set(dir(st))
    assert {"scalar", "f64x4", "f32x8", "f64x8", "f32x16", "auto"} <= set(st.KERNELS)
    assert {"sum", "mean", "max", "min", "voxel-sum", "emission-absorption"} == set(
        st.INTEGRATORS
    )


def _native():
    return importlib.import_module(_cpu.module_name(), "spherical_traversal")


def _stub_parameters(function):
    """``(name, default)`` of a stub function's parameters (``inspect.Parameter.empty``
    where it has none), leaving out ``self`` and ``cls``."""
    args = function.args.args
    defaults = [inspect.Parameter.empty] * (len(args) - len(function.args.defaults))
    defaults += [ast.literal_eval(d) for d in function.args.defaults]
    return [(a.arg, d) for a, d in zip(args, defaults) if a.arg not in ("self", "cls")]


def _parameters(signature):
    return [
        (p.name, p.default) for p in signature.parameters.values() if p.name not in ("self", "cls")
    ]


def test_the_stub_has_the_extension_modules_signatures():
    native = _native()
    tree = ast.parse(Path(st.__file__).with_name("_native.pyi").read_text())
    checked = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            got = _parameters(inspect.signature(getattr(native, node.name)))
            assert _stub_parameters(node) == got, node.name
            checked.append(node.name)
        if isinstance(node, ast.ClassDef):
            cls = getattr(native, node.name)
            for method in node.body:
                if not isinstance(method, ast.FunctionDef) or any(
                    isinstance(d, ast.Name) and d.id == "property" for d in method.decorator_list
                ):
                    continue
                # The constructor's signature is the class's.
                target = cls if method.name == "__new__" else getattr(cls, method.name)
                got = _parameters(inspect.signature(target))
                assert _stub_parameters(method) == got, f"{node.name}.{method.name}"
                checked.append(f"{node.name}.{method.name}")
    assert {"walk_spherical_volume", "SphericalGrid.__new__", "SphericalGrid.project"} <= set(
        checked
    )
    # Every public method of the extension's class is in the stub.
    public = {f"SphericalGrid.{n}" for n in vars(native.SphericalGrid) if not n.startswith("_")}
    properties = {
        f"SphericalGrid.{n}"
        for n, v in vars(native.SphericalGrid).items()
        if inspect.isdatadescriptor(v)
    }
    assert public - properties <= set(checked)


@pytest.mark.parametrize("method", ["walk", "walk_many", "project"])
def test_the_package_passes_every_parameter_and_holds_the_defaults(method):
    # The extension's methods take every argument (no defaults of their own); the
    # package's methods have the same parameters, in order, and the defaults.
    native = inspect.signature(getattr(_native().SphericalGrid, method))
    package = inspect.signature(getattr(st.SphericalGrid, method))
    assert [n for n, _ in _parameters(native)] == [n for n, _ in _parameters(package)]
    assert all(d is inspect.Parameter.empty for _, d in _parameters(native))


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"), reason="x86-64 only")
def test_the_highest_level_the_cpu_has_and_the_wheel_holds_is_imported():
    v4 = V3 + ("avx512f", "avx512dq", "avx512cd", "avx512bw", "avx512vl")
    levels = (("_v4", v4), ("_v3", V3))
    both = {"._v4._native", "._v3._native"}.__contains__
    assert _cpu.module_name(levels, flags=set(v4), has_module=both) == "._v4._native"
    # Without one of AVX-512's features, the x86-64-v3 build; without AVX2 too, the
    # baseline build, which every x86-64 CPU runs.
    assert _cpu.module_name(levels, set(v4) - {"avx512bw"}, both) == "._v3._native"
    assert _cpu.module_name(levels, set(V3) - {"fma"}, both) == "._native"
    assert _cpu.module_name(levels, {"sse2"}, both) == "._native"
    # A level the wheel does not hold is skipped; a source build lists none.
    only_v3 = {"._v3._native"}.__contains__
    assert _cpu.module_name(levels, set(v4), only_v3) == "._v3._native"
    assert _cpu.module_name(levels, set(v4), lambda name: False) == "._native"
    assert _cpu.module_name((), set(v4), both) == "._native"
    # This package imported the module its own choice names.
    assert st._native.__name__ == "spherical_traversal" + _cpu.module_name()


@pytest.mark.skipif(
    platform.system() != "Linux" or platform.machine() != "x86_64", reason="Linux on x86-64"
)
def test_the_flags_of_this_machine_are_read():
    # Every x86-64 CPU has SSE2.
    assert "sse2" in _cpu.cpu_flags()


@pytest.mark.skipif(
    importlib.util.find_spec("spherical_traversal._v3") is None,
    reason="a wheel from python/build-wheel (with its builds per CPU level) is not installed",
)
def test_the_wheels_builds_give_the_same_results():
    flags = _cpu.cpu_flags() or frozenset()
    runnable = ["_native"] + [
        f"{package}._native" for package, features in _cpu.LEVELS if _cpu.runs(features, flags)
    ]
    if len(runnable) < 2:
        pytest.skip("this CPU runs only the wheel's baseline build")
    builds = [importlib.import_module(f"spherical_traversal.{m}") for m in runnable]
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
            first, *others = (g.walk_many(origins, directions, kernel=kernel) for g in grids)
            for other, name in zip(others, runnable[1:]):
                assert all(
                    np.array_equal(a, b, equal_nan=True) for a, b in zip(first, other)
                ), (kernel, name)
            for integrator in ("sum", "max", "emission-absorption"):
                kwargs = dict(view=(1, -2, 0.5), size=(64, 48), kernel=kernel,
                              integrator=integrator)
                if integrator == "emission-absorption":
                    kwargs["absorption"] = field
                first, *others = (g.project(field, **kwargs) for g in grids)
                for other, name in zip(others, runnable[1:]):
                    assert np.array_equal(first, other, equal_nan=True), (kernel, integrator, name)
