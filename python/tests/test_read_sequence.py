# LABELS: python sim
# NEEDS: twist-gen twist-estimate
"""read_sequence gives every event, detection, ground-truth and IMU row of the files."""
import shutil

import h5py
import numpy as np
import pytest

import twist
from conftest import read_csv, run_tool


def test_every_event(room):
    seq = twist.read_sequence(room)
    with h5py.File(room / "events.h5", "r") as f:
        t, x, y, p = (f["events"][k][:] for k in ("t", "x", "y", "p"))
    assert len(t) > 10000
    assert len(seq.events) == len(t)
    assert seq.events.dtype.names == ("t", "x", "y", "p")
    assert seq.events["t"].dtype == np.int64 and seq.events["x"].dtype == np.uint16
    for name, col in zip("txyp", (t, x, y, p)):
        np.testing.assert_array_equal(seq.events[name], col, err_msg=name)


def test_every_detection(room):
    seq = twist.read_sequence(room)
    rows = read_csv(room / "radar.csv")
    assert len(rows) > 1000
    assert len(seq.radar) == len(rows)
    names = ("t_ns", "radar", "x", "y", "z", "doppler", "snr_db")
    assert seq.radar.dtype.names == names
    np.testing.assert_array_equal(seq.radar["t_ns"], rows[:, 0].astype(np.int64))
    for i, name in enumerate(names[1:], start=1):
        np.testing.assert_array_equal(seq.radar[name].astype(float), rows[:, i], err_msg=name)


def test_groundtruth_imu_and_info(room):
    seq = twist.read_sequence(room)
    for part, fname in ((seq.groundtruth, "groundtruth.csv"), (seq.imu, "imu.csv")):
        rows = read_csv(room / fname)
        header = (room / fname).read_text().splitlines()[0].split(",")
        assert list(part.dtype.names) == header
        assert len(part) == len(rows) > 10
        for i, name in enumerate(header):
            if name in ("qx", "qy", "qz", "qw"):  # the reader normalises T_W_B's quaternion
                np.testing.assert_allclose(part[name], rows[:, i], rtol=0, atol=1e-15, err_msg=name)
            else:
                np.testing.assert_array_equal(part[name].astype(float), rows[:, i], err_msg=fname + ":" + name)
    info = seq.info
    assert info["format"] == "twist-sequence/1"
    assert info["duration_ns"] == 400000000 and info["scene"] == "room" and info["profile"] == "flip"
    cam = seq.camera
    assert cam["width"] > 0 and cam["fx"] > 0 and len(cam["T_B_S"]["q_xyzw"]) == 4
    assert seq.events["x"].max() < cam["width"] and seq.events["y"].max() < cam["height"]
    assert len(seq.radars) == int(seq.radar["radar"].max()) + 1
    assert {"name", "dims", "T_B_S", "time_offset_ns", "noise"} <= set(seq.radars[0])
    text = (room / "sequence.yaml").read_text()
    for key in ("fx", "fy", "cx", "cy"):
        assert ("%s: " % key) in text
    assert "Sequence(" in repr(seq)


def test_bad_row_raises_input_error_as_the_cli(room, tmp_path, bin_dir):
    bad = tmp_path / "bad"
    shutil.copytree(room, bad)
    lines = (bad / "radar.csv").read_text().splitlines(keepends=True)
    fields = lines[4].split(",")
    fields[5] = "abc"  # doppler of the 4th detection, line 5
    lines[4] = ",".join(fields)
    (bad / "radar.csv").write_text("".join(lines))
    with pytest.raises(twist.InputError) as e:
        twist.read_sequence(bad)
    msg = str(e.value)
    assert isinstance(e.value, ValueError)
    assert msg.startswith(str(bad / "radar.csv") + ":5:"), msg
    cli = run_tool(bin_dir, "twist-estimate", "--seq", bad, "--out", tmp_path / "est", "-q", ok=False)
    assert cli.returncode == 1
    assert cli.stderr.strip() == "twist-estimate: error: " + msg


def test_missing_folder(tmp_path):
    with pytest.raises(twist.InputError, match="does not exist"):
        twist.read_sequence(tmp_path / "nothing")


def test_generator_notes_are_kept(room, tmp_path):
    d = tmp_path / "notes"
    shutil.copytree(room, d)
    with open(d / "sequence.yaml", "a") as f:
        f.write("generator:\n  tool: twist-convert\n  topics: [/cam0/events, /radar]\n  rate: 2.5\n  n: 3\n  ok: true\n")
    seq = twist.read_sequence(d)
    assert seq.info["generator"] == {"tool": "twist-convert", "topics": ["/cam0/events", "/radar"], "rate": 2.5,
                                     "n": 3, "ok": True}
    # The info dict, notes included, reads back as the estimator's calibration.
    est = twist.estimate(seq)
    assert len(est["twist"]["t_ns"]) == len(twist.estimate(room)["twist"]["t_ns"])


def test_events_txt_reads_the_same(room, tmp_path):
    # The Event Camera Dataset's events.txt ("t x y p", t in seconds) instead of events.h5.
    d = tmp_path / "txt"
    shutil.copytree(room, d)
    seq = twist.read_sequence(room)
    ev = seq.events
    (d / "events.h5").unlink()
    with open(d / "events.txt", "w") as f:
        for t, x, y, p in zip(ev["t"].tolist(), ev["x"].tolist(), ev["y"].tolist(), ev["p"].tolist()):
            f.write("%d.%09d %d %d %d\n" % (t // 1000000000, t % 1000000000, x, y, p))
    txt = twist.read_sequence(d)
    assert txt.files["events"].endswith("events.txt")
    for k in "txyp":
        np.testing.assert_array_equal(txt.events[k], ev[k], err_msg=k)
