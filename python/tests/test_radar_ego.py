# LABELS: python unit
"""twist.radar_ego on exact synthetic scans recovers v_S; bad input raises with a clear message."""
import numpy as np
import pytest

import twist


def scan(v, n=60, dims=3, seed=0):
    """Static points in front of the radar and their exact Doppler d = -h^T v."""
    rng = np.random.default_rng(seed)
    az = rng.uniform(-1.0, 1.0, n)
    el = rng.uniform(-0.4, 0.4, n) if dims == 3 else np.zeros(n)
    r = rng.uniform(2.0, 20.0, n)
    p = np.stack([r * np.cos(el) * np.cos(az), r * np.cos(el) * np.sin(az), r * np.sin(el)], axis=1)
    h = p / np.linalg.norm(p, axis=1, keepdims=True)
    return p, -h @ np.asarray(v, dtype=float)


NOISE = {"doppler": 0.02, "range": 0.0, "azimuth": 0.0, "elevation": 0.0}


def test_exact_scan_recovers_v():
    v = np.array([1.2, -0.4, 0.3])
    p, d = scan(v)
    r = twist.radar_ego(p, d, noise=NOISE)
    assert r["ok"], r["reason"]
    np.testing.assert_allclose(r["v_S"], v, rtol=0, atol=1e-9)
    assert r["inlier"].dtype == bool and r["inlier"].all() and r["num_inliers"] == len(d)
    assert r["cov"].shape == (3, 3)
    assert np.all(np.linalg.eigvalsh(r["cov"]) > 0)
    lsq = twist.radar_ego(p, d, noise=NOISE, plain_lsq=True)
    np.testing.assert_allclose(lsq["v_S"], v, rtol=0, atol=1e-9)


def test_outliers_are_found():
    v = np.array([-2.0, 0.7, 0.1])
    p, d = scan(v, n=80, seed=1)
    rng = np.random.default_rng(2)
    out = rng.choice(len(d), 20, replace=False)
    d = d.copy()
    d[out] += rng.choice([-1, 1], len(out)) * rng.uniform(1.0, 3.0, len(out))  # moving objects
    r = twist.radar_ego(p, d, noise=NOISE, seed=5)
    assert r["ok"], r["reason"]
    np.testing.assert_allclose(r["v_S"], v, rtol=0, atol=1e-9)
    expected = np.ones(len(d), bool)
    expected[out] = False
    np.testing.assert_array_equal(r["inlier"], expected)
    # The baseline takes every detection and is off.
    assert np.linalg.norm(twist.radar_ego(p, d, noise=NOISE, plain_lsq=True)["v_S"] - v) > 0.01


def test_2d_radar():
    v = np.array([3.0, -0.5, 0.0])
    p, d = scan(v, dims=2, seed=3)
    r = twist.radar_ego(p, d, dims=2, noise=NOISE)
    assert r["ok"], r["reason"]
    np.testing.assert_allclose(r["v_S"][:2], v[:2], rtol=0, atol=1e-9)
    assert np.isnan(r["v_S"][2]) and not r["vz_observable"]


def test_config_section_is_used():
    p, d = scan([1.0, 0.0, 0.0], n=10)
    assert twist.radar_ego(p, d, noise=NOISE)["ok"]
    r = twist.radar_ego(p, d, noise=NOISE, config={"radar": {"min_inliers": 20}})
    assert not r["ok"] and r["reason"]
    assert np.isnan(r["v_S"]).all()


def test_bad_input_raises():
    p, d = scan([1.0, 0.0, 0.0], n=10)
    with pytest.raises(ValueError, match=r"points must have shape \(N, 3\), got \(10, 2\)"):
        twist.radar_ego(p[:, :2], d)
    with pytest.raises(ValueError, match=r"doppler: expected 10 values, got 9"):
        twist.radar_ego(p, d[:9])
    q = p.copy()
    q[4, 1] = np.nan
    with pytest.raises(ValueError, match=r"points\[4\] is not finite"):
        twist.radar_ego(q, d)
    e = d.copy()
    e[7] = np.inf
    with pytest.raises(ValueError, match=r"doppler\[7\] is not finite"):
        twist.radar_ego(p, e)
    with pytest.raises(ValueError, match=r"noise.doppler: must be >= 0"):
        twist.radar_ego(p, d, noise={"doppler": -1.0})
    with pytest.raises(ValueError, match=r"noise.speed: unknown key"):
        twist.radar_ego(p, d, noise={"speed": 1.0})
    with pytest.raises(ValueError, match=r"dims must be 2 or 3"):
        twist.radar_ego(p, d, dims=4)
    with pytest.raises(twist.InputError, match=r"^config: radar.min_inliers"):
        twist.radar_ego(p, d, config={"radar": {"min_inliers": "many"}})
    with pytest.raises(TypeError, match=r"expected numbers"):
        twist.radar_ego(p, np.array(["a"] * 10))
