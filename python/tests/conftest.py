"""Fixtures of the Python tests: the tools' folder and the shared room sequence.

ctest sets TWIST_BIN_DIR (build/bin) and TWIST_ROOM_SEQUENCE (made by the ctest fixture
python_room_sequence with twist-gen); run by hand, the sequence is generated once per session.
"""
import os
import pathlib
import subprocess

import numpy as np
import pytest

import twist

# What python_room_sequence (python/CMakeLists.txt) gives twist-gen.
ROOM = dict(scene="room", profile="flip", duration=0.4, seed=3, noise="realistic")


@pytest.fixture(scope="session")
def bin_dir():
    d = os.environ.get("TWIST_BIN_DIR")
    assert d, "TWIST_BIN_DIR (build/bin) is not set; run through ctest or set it"
    return pathlib.Path(d)


@pytest.fixture(scope="session")
def room(tmp_path_factory):
    d = os.environ.get("TWIST_ROOM_SEQUENCE")
    if d and (pathlib.Path(d) / "sequence.yaml").exists():
        return pathlib.Path(d)
    out = tmp_path_factory.mktemp("room") / "room"
    twist.generate(out=out, **ROOM)
    return out


def run_tool(bin_dir, tool, *args, ok=True):
    """Runs build/bin/<tool> with args; returns the CompletedProcess (checked when ok)."""
    p = subprocess.run([str(bin_dir / tool)] + [str(a) for a in args], capture_output=True, text=True)
    if ok:
        assert p.returncode == 0, "%s failed (%d): %s" % (tool, p.returncode, p.stderr)
    return p


def read_csv(path):
    """A table file as a 2-D float array (header skipped), NaN kept."""
    a = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return a


def assert_close(a, b, what, atol=1e-9):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    assert a.shape == b.shape, "%s: shapes %s and %s" % (what, a.shape, b.shape)
    np.testing.assert_allclose(a, b, rtol=0, atol=atol, equal_nan=True, err_msg=what)
