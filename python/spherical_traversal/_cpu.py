"""The choice of the compiled module at import.

A wheel built for distribution holds the module compiled three times on x86-64: for the
x86-64 baseline (which every x86-64 CPU runs), for x86-64-v3 (AVX2, FMA, BMI1/2, MOVBE
and the rest of that level) and for x86-64-v4 (AVX-512). The package imports the highest
level whose features this CPU has, so that every kernel runs at that CPU's speed (``auto``
among them: ``f64x8`` with AVX-512). All three give the same results bit for bit."""

from __future__ import annotations

import functools
import importlib.util
import platform
from typing import AbstractSet, Callable, FrozenSet, Iterable, Optional, Sequence, Tuple

try:
    # Written by python/build-wheel into wheels for distribution; absent in source builds,
    # which are compiled for the machine they are built on.
    from ._wheel_cpu import LEVELS  # type: ignore[import-not-found]
except ImportError:
    LEVELS: Tuple[Tuple[str, Tuple[str, ...]], ...] = ()


@functools.lru_cache(maxsize=None)
def cpu_flags() -> Optional[FrozenSet[str]]:
    """The CPU's feature flags as Linux names them, or None where they cannot be read
    (read once, at import)."""
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("flags"):
                    return frozenset(line.split(":", 1)[1].split())
    except OSError:
        pass
    return None


def _on_x86_64() -> bool:
    """Whether this is an x86-64 machine, the only one the wheel's CPU levels concern."""
    return platform.machine().lower() in ("x86_64", "amd64")


def runs(features: Iterable[str], flags: AbstractSet[str]) -> bool:
    """Whether a CPU with `flags` has every one of `features` (a build's level)."""
    return all(f in flags for f in features)


def _has_module(name: str) -> bool:
    """Whether the package holds the compiled module `name` (relative to the package)."""
    try:
        return importlib.util.find_spec(name, __package__) is not None
    except ModuleNotFoundError:  # its subpackage is absent
        return False


def module_name(
    levels: Sequence[Tuple[str, Iterable[str]]] = LEVELS,
    flags: Optional[AbstractSet[str]] = None,
    has_module: Callable[[str], bool] = _has_module,
) -> str:
    """The compiled module to import, relative to the package: of the wheel's builds
    (``levels``: subpackage and the CPU features it needs, highest level first), the first
    that the wheel holds and whose features this CPU has, as ``._v4._native``; else
    ``._native`` (the wheel's baseline build, or a source build)."""
    if not levels or not _on_x86_64():
        return "._native"
    flags = cpu_flags() if flags is None else flags
    if flags is None:
        return "._native"
    for package, features in levels:
        name = f".{package}._native"
        if runs(features, flags) and has_module(name):
            return name
    return "._native"
