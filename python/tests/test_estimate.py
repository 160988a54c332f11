# LABELS: python sim
# NEEDS: twist-gen twist-estimate
"""twist.estimate gives twist-estimate's numbers (twist.csv, front_*.csv) to 1e-9, from a folder
and from read_sequence's object, with and without a config."""
import numpy as np
import pytest

import twist
from conftest import assert_close, read_csv, run_tool

# A config that changes every part's output (checked below), as a dict and as the YAML file the
# command line gets.
CONFIG = {"events": {"output_rate_hz": 250, "sae": {}}, "smoother": {"loss": "huber"}, "pipeline": {"seed": 7}}
CONFIG_YAML = "events:\n  output_rate_hz: 250\n  sae: {}\nsmoother:\n  loss: huber\npipeline:\n  seed: 7\n"


def cli(bin_dir, seq, out, config_file=None):
    args = ["--seq", seq, "--out", out, "-q"] + (["--config", config_file] if config_file else [])
    run_tool(bin_dir, "twist-estimate", *args)
    return out


def assert_equals_cli(est, out):
    tw = read_csv(out / "twist.csv")
    assert len(tw) > 20
    assert_close(est["twist"]["t_ns"], tw[:, 0], "twist t_ns", atol=0)
    for i, k in enumerate(("vx", "vy", "vz", "wx", "wy", "wz"), start=1):
        assert_close(est["twist"][k], tw[:, i], "twist " + k)
    for part, names in (("front_linear", ("vx", "vy", "vz")), ("front_angular", ("wx", "wy", "wz"))):
        rows = read_csv(out / (part + ".csv"))
        e = est[part]
        assert len(rows) > 5
        assert_close(e["t_ns"], rows[:, 0], part + " t_ns", atol=0)
        for i, k in enumerate(names, start=1):
            assert_close(e[k], rows[:, i], part + " " + k)
        cov = e["cov"]
        assert cov.shape == (len(rows), 3, 3)
        upper = np.stack([cov[:, 0, 0], cov[:, 0, 1], cov[:, 0, 2], cov[:, 1, 1], cov[:, 1, 2], cov[:, 2, 2]], axis=1)
        assert_close(upper, rows[:, 4:10], part + " covariance")
    traj = np.loadtxt(out / "trajectory_tum.txt", ndmin=2)
    t = est["trajectory"]
    assert_close(t["t_ns"] * 1e-9, traj[:, 0], "trajectory t")
    for i, k in enumerate(("px", "py", "pz", "qx", "qy", "qz", "qw"), start=1):
        assert_close(t[k], traj[:, i], "trajectory " + k)


@pytest.fixture(scope="module")
def default_cli(room, bin_dir, tmp_path_factory):
    return cli(bin_dir, room, tmp_path_factory.mktemp("est") / "default")


@pytest.fixture(scope="module")
def config_cli(room, bin_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("est_config")
    (d / "config.yaml").write_text(CONFIG_YAML)
    return cli(bin_dir, room, d / "est", d / "config.yaml"), d / "config.yaml"


def test_folder_equals_cli(room, default_cli):
    est = twist.estimate(room)
    assert_equals_cli(est, default_cli)
    s = est["summary"]
    assert s["scans"] == len(read_csv(default_cli / "front_linear.csv"))
    assert s["twist_samples"] == len(est["twist"]["t_ns"]) and "twist samples" in s["text"]
    cov = est["twist"]["cov"]
    assert cov.shape == (len(est["twist"]["t_ns"]), 6, 6)
    assert_close(cov, np.transpose(cov, (0, 2, 1)), "twist covariance symmetric")
    # A component's variance is there exactly where its value is (the smoother writes NaN for
    # both where the spline would only extrapolate), and positive.
    var = np.diagonal(cov, axis1=1, axis2=2)
    vals = np.stack([est["twist"][k] for k in ("vx", "vy", "vz", "wx", "wy", "wz")], axis=1)
    assert (np.isfinite(var) == np.isfinite(vals)).all()
    assert (var[np.isfinite(var)] > 0).all() and np.isfinite(var).mean() > 0.5


def test_sequence_object_equals_cli(room, default_cli):
    assert_equals_cli(twist.estimate(twist.read_sequence(room)), default_cli)


def test_config_dict_and_file_equal_cli(room, default_cli, config_cli):
    out, config_file = config_cli
    assert_equals_cli(twist.estimate(room, config=CONFIG), out)
    assert_equals_cli(twist.estimate(twist.read_sequence(room), config=CONFIG), out)
    assert_equals_cli(twist.estimate(room, config=config_file), out)
    # The config matters: half the event front-end's rate, other twist numbers.
    n_default = len(read_csv(default_cli / "front_angular.csv"))
    n_config = len(read_csv(out / "front_angular.csv"))
    assert abs(n_config - n_default / 2) <= 2, (n_config, n_default)
    assert not np.allclose(read_csv(out / "twist.csv")[:, 1], read_csv(default_cli / "twist.csv")[:, 1])


def test_modified_sequence_is_estimated_as_it_is(room, bin_dir, tmp_path):
    # Without its radar, the object estimates as the folder does with the radar switched off.
    seq = twist.read_sequence(room)
    seq.radar = None
    (tmp_path / "c.yaml").write_text("pipeline:\n  use_radar: false\n")
    out = cli(bin_dir, room, tmp_path / "est", tmp_path / "c.yaml")
    est = twist.estimate(seq)
    assert est["front_linear"] is None
    assert not (out / "front_linear.csv").exists()
    assert_close(est["front_angular"]["wx"], read_csv(out / "front_angular.csv")[:, 1], "front_angular wx")
    assert_close(est["twist"]["vx"], read_csv(out / "twist.csv")[:, 1], "twist vx")


@pytest.mark.parametrize("bad", [
    {"events": {"no_such_key": 1}},
    {"events": {"output_rate_hz": -5}},
    {"smoother": {"loss": "no_such_loss"}},
    {"pipeline": {"use_radar": "maybe"}},
])
def test_bad_config_same_error_as_cli(room, bin_dir, tmp_path, bad):
    import json

    with pytest.raises(twist.InputError) as e:
        twist.estimate(room, config=bad)
    msg = str(e.value)
    assert msg.startswith("config: "), msg
    # The same YAML as a file: twist-estimate's message is "file:line: " + the same problem.
    (tmp_path / "bad.yaml").write_text(json.dumps(bad))  # JSON is YAML
    p = run_tool(bin_dir, "twist-estimate", "--seq", room, "--out", tmp_path / "est", "--config", tmp_path / "bad.yaml",
                 ok=False)
    assert p.returncode == 1
    prefix = "twist-estimate: error: %s:1: " % (tmp_path / "bad.yaml")
    assert p.stderr.strip() == prefix + msg[len("config: "):], (p.stderr, msg)


def test_bad_arrays_raise(room):
    seq = twist.read_sequence(room)
    seq.events = seq.events.copy()
    seq.events["t"][1000] = seq.events["t"][999] - 1000  # back in time
    with pytest.raises(twist.InputError, match="back|order|sorted"):
        twist.estimate(seq)
    seq = twist.read_sequence(room)
    seq.radar = seq.radar.copy()
    seq.radar["doppler"][3] = np.nan
    with pytest.raises(twist.InputError, match="not finite"):
        twist.estimate(seq)
    with pytest.raises(TypeError, match="config"):
        twist.estimate(room, config=3)
