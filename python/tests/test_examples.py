"""The Python examples run and do what they say."""

import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLES = ROOT / "examples" / "python"


def run(name, *args):
    done = subprocess.run(
        [sys.executable, EXAMPLES / name, *args], capture_output=True, text=True, check=True
    )
    return done.stdout


def test_seed_example_prints_the_seed_documents_voxels():
    lines = run("seed_example.py").splitlines()
    voxels = [line.split("]")[0] + "]" for line in lines]
    assert voxels == ["[1, 2, 2]", "[2, 2, 2]", "[3, 2, 2]", "[4, 2, 2]",
                      "[4, 0, 0]", "[3, 0, 0]", "[2, 0, 0]", "[1, 0, 0]"]


def test_yt_projection_writes_a_png(tmp_path):
    pytest.importorskip("yt")
    out = tmp_path / "image.png"
    assert "wrote" in run("yt_projection.py", str(out))
    header = out.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(header[16:20], "big") == int.from_bytes(header[20:24], "big") == 512


def test_dask_tiles_equal_the_single_call():
    pytest.importorskip("distributed")
    assert "equal bit for bit" in run("dask_tiles.py")


def test_yt_sightline_gives_the_exact_column():
    pytest.importorskip("yt")
    lines = run("yt_sightline.py").splitlines()
    difference = float(lines[-1].split()[-1])
    assert "column density" in lines[-3] and difference < 1e-12
