# LABELS: python sim
# NEEDS: twist-gen
"""EventFrontEnd fed in chunks gives estimate's front_angular (an events-only run, where the
pipeline's event front-end gets no radar velocity), whatever the chunks."""
import numpy as np
import pytest

import twist
from conftest import assert_close

EVENTS_ONLY = {"pipeline": {"use_radar": False}}


def run_frontend(seq, config, chunk):
    fe = twist.EventFrontEnd(seq.camera, config)
    parts = []
    for i in range(0, len(seq.events), chunk):
        fe.feed(seq.events[i:i + chunk])
        parts.append(fe.take())
    fe.flush()
    parts.append(fe.take())
    assert fe.stats["events"] == len(seq.events)
    return {k: np.concatenate([p[k] for p in parts]) for k in ("t_ns", "w", "cov")}


@pytest.mark.parametrize("config", [EVENTS_ONLY, {"pipeline": {"use_radar": False}, "events": {"output_rate_hz": 300}}])
def test_chunks_equal_estimate(room, config):
    seq = twist.read_sequence(room)
    est = twist.estimate(room, config)["front_angular"]
    assert len(est["t_ns"]) > 50
    for chunk in (7919, 100000):
        fe = run_frontend(seq, config, chunk)
        assert_close(fe["t_ns"], est["t_ns"], "t_ns", atol=0)
        assert_close(fe["w"], np.stack([est["wx"], est["wy"], est["wz"]], axis=1), "w")
        assert_close(fe["cov"], est["cov"], "cov")


def test_with_radar_velocities_equals_full_run(room):
    # In the full pipeline the front-end gets each solved scan's v_B (front_linear's row) at the
    # scan's body time, after the events before it: the same feed gives the same front_angular.
    seq = twist.read_sequence(room)
    est = twist.estimate(seq)
    lin, ang = est["front_linear"], est["front_angular"]
    assert est["summary"]["scans_ok"] == est["summary"]["scans"] == len(lin["t_ns"]) > 3
    body_t = seq.events["t"] + seq.camera["time_offset_ns"]
    fe = twist.EventFrontEnd(seq.camera)
    parts, i = [], 0
    for k, t in enumerate(lin["t_ns"]):
        j = int(np.searchsorted(body_t, t, side="left"))
        fe.feed(seq.events[i:j])
        i = j
        fe.set_linear_velocity(int(t), [lin["vx"][k], lin["vy"][k], lin["vz"][k]])
        parts.append(fe.take())
    fe.feed(seq.events[i:])
    fe.flush()
    parts.append(fe.take())
    assert_close(np.concatenate([p["t_ns"] for p in parts]), ang["t_ns"], "t_ns", atol=0)
    assert_close(np.concatenate([p["w"] for p in parts]), np.stack([ang["wx"], ang["wy"], ang["wz"]], axis=1), "w")
    # Without the velocities the camera's translation is unmodelled: other numbers.
    alone = run_frontend(seq, None, 100000)
    # (compared where both have an estimate: the still phases differ in length too)
    _, ia, ib = np.intersect1d(alone["t_ns"], ang["t_ns"], return_indices=True)
    assert len(ia) > 100
    assert not np.allclose(alone["w"][ia], np.stack([ang["wx"], ang["wy"], ang["wz"]], axis=1)[ib], rtol=0, atol=1e-6)


def test_sequence_as_camera_and_bad_input(room):
    seq = twist.read_sequence(room)
    fe = twist.EventFrontEnd(seq)
    fe.feed(seq.events[:1000])
    bad = seq.events[1000:1010].copy()
    bad["t"][5] = bad["t"][4] - 1
    with pytest.raises(twist.InputError, match="back|order|sorted"):
        fe.feed(bad)
    outside = seq.events[2000:2001].copy()
    outside["x"] = seq.camera["width"]
    with pytest.raises(twist.InputError):
        twist.EventFrontEnd(seq).feed(outside)
    cam = dict(seq.camera, fx=-1.0)
    with pytest.raises(twist.InputError, match=r"^camera: camera.fx: must be > 0"):
        twist.EventFrontEnd(cam)
    with pytest.raises(KeyError, match="no field p"):
        twist.EventFrontEnd(seq).feed({"t": seq.events["t"], "x": seq.events["x"], "y": seq.events["y"]})
    with pytest.raises(ValueError, match=r"polarity must be 1 or 0"):
        twist.EventFrontEnd(seq).feed({"t": [1], "x": [1], "y": [1], "p": [2]})
