"""Shared fixtures: the repository's Rust command-line examples, as the reference the
Python results must equal bit for bit."""

import os
import subprocess
from pathlib import Path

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
