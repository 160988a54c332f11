# LABELS: python sim
# NEEDS: twist-gen twist-estimate twist-eval
"""twist.generate writes what twist-gen writes; twist.evaluate gives twist-eval --json's metrics."""
import json
import math

import h5py
import numpy as np
import pytest

import twist
from conftest import ROOM, run_tool


def test_generate_equals_twist_gen(room, tmp_path):
    out = twist.generate(out=tmp_path / "py", **ROOM)
    assert out == str(tmp_path / "py")
    for f in ("sequence.yaml", "radar.csv", "groundtruth.csv", "imu.csv"):
        assert (tmp_path / "py" / f).read_bytes() == (room / f).read_bytes(), f
    with h5py.File(room / "events.h5", "r") as a, h5py.File(tmp_path / "py" / "events.h5", "r") as b:
        for k in "txyp":
            np.testing.assert_array_equal(a["events"][k][:], b["events"][k][:], err_msg=k)


def test_generate_refuses_bad_options(tmp_path):
    with pytest.raises(ValueError, match="noise must be 'none' or 'realistic'"):
        twist.generate(noise="loud", duration=0.1, out=tmp_path / "x")
    with pytest.raises(ValueError, match="duration must be > 0"):
        twist.generate(duration=-1, out=tmp_path / "x")
    with pytest.raises(TypeError, match="out"):
        twist.generate(duration=0.1)


def same(py, js, path):
    """The dict holds every key of the JSON with the same value (null: NaN; 10 digits)."""
    if isinstance(js, dict):
        assert isinstance(py, dict), path
        for k in js:
            assert k in py, "%s.%s missing" % (path, k)
            same(py[k], js[k], path + "." + k)
    elif isinstance(js, list):
        assert len(py) == len(js), path
        for i, (a, b) in enumerate(zip(py, js)):
            same(a, b, "%s[%d]" % (path, i))
    elif js is None:
        assert math.isnan(py), path
    else:
        assert py == pytest.approx(js, rel=1e-9, abs=1e-15), (path, py, js)


def test_evaluate_equals_twist_eval_json(room, bin_dir, tmp_path):
    est_dir = tmp_path / "est"
    run_tool(bin_dir, "twist-estimate", "--seq", room, "--out", est_dir, "-q")
    run_tool(bin_dir, "twist-eval", "--seq", room, "--est", est_dir, "--json", tmp_path / "m.json")
    js = json.loads((tmp_path / "m.json").read_text())
    for part in ("front", "back"):
        for k in ("lin_ave", "ang_ave", "lin_rmse", "ang_rmse", "coverage"):
            assert k in js[part], (part, k)
    assert js["back"]["lin_ave"] > 0 and js["back"]["ang_ave"] > 0
    from_folders = twist.evaluate(room, est_dir)
    same(from_folders, js, "evaluate(folders)")
    # In memory: read_sequence's ground truth, estimate's dict (its numbers are the files').
    seq = twist.read_sequence(room)
    same(twist.evaluate(seq, twist.estimate(seq)), js, "evaluate(objects)")
    # twist-eval --window
    run_tool(bin_dir, "twist-eval", "--seq", room, "--est", est_dir, "--json", tmp_path / "w.json", "--window", "0.1")
    w = json.loads((tmp_path / "w.json").read_text())
    same(twist.evaluate(room, est_dir, window_s=0.1), w, "evaluate(window 0.1)")
    assert w["trajectory"]["windows"] > from_folders["trajectory"]["windows"]


def test_evaluate_refusals(room, tmp_path):
    seq = twist.read_sequence(room)
    seq.groundtruth = None
    with pytest.raises(twist.InputError, match="no groundtruth"):
        twist.evaluate(seq, twist.estimate(room))
    with pytest.raises(twist.InputError, match="estimate folder does not exist"):
        twist.evaluate(room, tmp_path / "none")
    with pytest.raises(ValueError, match="no front_linear"):
        twist.evaluate(room, {"summary": {}})
