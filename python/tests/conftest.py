"""Shared fixtures: the repository's Rust program, `spherical-traversal`, as the reference
the Python results must equal bit for bit, and misaligned copies of arrays."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def rust_program():
    """``rust_program(command)``: the argument list that runs the Rust program's
    ``command`` (``project``, ``walk``), the program built once."""
    built = []

    def command(name):
        if not built:
            cargo = os.environ.get("CARGO", "cargo")
            subprocess.run(
                [cargo, "build", "--quiet", "-p", "spherical-traversal-cli"], cwd=ROOT, check=True
            )
            built.append(ROOT / "target" / "debug" / "spherical-traversal")
        return [built[0], name]

    return command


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
