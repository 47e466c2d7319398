"""The CPU check made at import: a wheel built for distribution targets x86-64-v3 (AVX2,
FMA, BMI1/2, MOVBE and the rest of that level) and must not start on a CPU without them,
where it would stop with an illegal instruction instead of a message."""

from __future__ import annotations

import platform
from typing import Iterable, Optional, Tuple

try:
    # Written by python/build-wheel into wheels for distribution; absent in source builds,
    # which are compiled for the machine they are built on.
    from ._wheel_cpu import REQUIRED_FEATURES  # type: ignore[import-not-found]
except ImportError:
    REQUIRED_FEATURES: Tuple[str, ...] = ()


def cpu_flags() -> Optional[set]:
    """The CPU's feature flags as Linux names them, or None where they cannot be read."""
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return None


def check(required: Iterable[str] = REQUIRED_FEATURES, flags: Optional[set] = None) -> None:
    """Raises ImportError if this CPU lacks a feature the build requires."""
    required = tuple(required)
    if not required or platform.machine().lower() not in ("x86_64", "amd64"):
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
