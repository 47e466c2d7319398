"""The CPU check made at import, and the choice of the compiled module.

A wheel built for distribution holds the module compiled for x86-64-v3 (AVX2, FMA, BMI1/2,
MOVBE and the rest of that level), which must not start on a CPU without them, where it
would stop with an illegal instruction instead of a message; and the same module compiled
for x86-64-v4 (AVX-512), which the package imports instead on a CPU that has it, so that
every kernel runs at that CPU's speed (``auto`` among them: ``f64x8`` with AVX-512)."""

from __future__ import annotations

import functools
import importlib.util
import platform
from typing import AbstractSet, FrozenSet, Iterable, Optional, Tuple

try:
    # Written by python/build-wheel into wheels for distribution; absent in source builds,
    # which are compiled for the machine they are built on.
    from ._wheel_cpu import REQUIRED_FEATURES, V4_FEATURES  # type: ignore[import-not-found]
except ImportError:
    REQUIRED_FEATURES: Tuple[str, ...] = ()
    V4_FEATURES: Tuple[str, ...] = ()


@functools.lru_cache(maxsize=None)
def cpu_flags() -> Optional[FrozenSet[str]]:
    """The CPU's feature flags as Linux names them, or None where they cannot be read
    (read once: the check and the choice of module at import both ask)."""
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


def check(
    required: Iterable[str] = REQUIRED_FEATURES, flags: Optional[AbstractSet[str]] = None
) -> None:
    """Raises ImportError if this CPU lacks a feature the build requires."""
    required = tuple(required)
    if not required or not _on_x86_64():
        return
    flags = cpu_flags() if flags is None else flags
    if flags is None:
        return
    missing = [f for f in required if f not in flags]
    if missing:
        raise ImportError(
            "this spherical_traversal wheel is built for x86-64-v3 CPUs (AVX2 and FMA), and "
            f"this CPU lacks {', '.join(missing)}. Install it from source instead, which "
            "builds for the CPU it runs on: pip install --no-binary spherical-traversal "
            "spherical-traversal, or pip install ./python in a checkout of the repository."
        )


def module_name(
    v4_features: Iterable[str] = V4_FEATURES,
    flags: Optional[AbstractSet[str]] = None,
    has_v4_module: Optional[bool] = None,
) -> str:
    """The compiled module to import, relative to the package: ``._v4._native`` where the
    wheel holds the x86-64-v4 build and this CPU has every feature it needs, ``._native``
    (the build for the wheel's baseline, or a source build) elsewhere."""
    v4_features = tuple(v4_features)
    if not v4_features or not _on_x86_64():
        return "._native"
    if has_v4_module is None:
        try:
            has_v4_module = importlib.util.find_spec(__package__ + "._v4._native") is not None
        except ModuleNotFoundError:  # no `_v4` package at all
            has_v4_module = False
    flags = cpu_flags() if flags is None else flags
    if has_v4_module and flags is not None and all(f in flags for f in v4_features):
        return "._v4._native"
    return "._native"
