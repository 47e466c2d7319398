"""Shared fixtures: the repository's Rust command-line examples, as the reference the
Python results must equal bit for bit, and misaligned copies of arrays."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def rust_example():
    """``rust_example(name)``: the path of the Rust example ``name``, built once."""
    built = {}

    def path(name):
        if name not in built:
            cargo = os.environ.get("CARGO", "cargo")
            subprocess.run([cargo, "build", "--quiet", "--example", name], cwd=ROOT, check=True)
            built[name] = ROOT / "target" / "debug" / "examples" / name
        return built[name]

    return path


@pytest.fixture(scope="session")
def misaligned():
    """``misaligned(a)``: a copy of ``a`` whose elements start one byte past an aligned
    address (as arrays unpickled from a buffer can)."""

    def copy(a):
        a = np.ascontiguousarray(a)
        raw = np.zeros(a.nbytes + 1, dtype=np.uint8)[1:]
        out = np.frombuffer(raw, dtype=a.dtype).reshape(a.shape)
        out[...] = a
        assert not out.flags.aligned
        return out

    return copy
