"""The estimator, its front-ends, the generator and the metrics (wrappers of twist._twist)."""

import os

from . import _twist
from ._twist import InputError
from ._sequence import IMU_FIELDS, RADAR_FIELDS, Sequence, columns_of

_EVENT_NAMES = ("t", "x", "y", "p")
_RADAR_NAMES = tuple(f[0] for f in RADAR_FIELDS)
_IMU_NAMES = tuple(f[0] for f in IMU_FIELDS)


def estimate(path_or_sequence, config=None):
    """Runs the estimator (radar and event front-ends, fixed-lag smoother) as ``twist-estimate``.

    Args:
        path_or_sequence: a sequence folder (its files streamed as twist-estimate reads them), or
            a :class:`Sequence` (its arrays and info as they are now).
        config: None (the defaults), a YAML file path, or a dict with the same keys (sections
            ``pipeline``, ``radar``, ``events``, ``smoother``, ``mount_yaw``, ``preset``), read by
            the estimator's option reader: a bad key or value raises :class:`twist.InputError`
            ``"config: events.sae.window_ns: must be > 0, read 0"``.

    Returns:
        A dict of what twist-estimate writes, None for a file it would not write:
        ``"twist"``: ``t_ns``, ``vx``, ``vy``, ``vz``, ``wx``, ``wy``, ``wz`` (twist.csv's columns,
        NaN where unobservable) and ``cov`` (N, 6, 6) of (v_B, w_B);
        ``"front_linear"``: ``t_ns``, ``vx``, ``vy``, ``vz``, ``cov`` (N, 3, 3) (front_linear.csv);
        ``"front_angular"``: ``t_ns``, ``wx``, ``wy``, ``wz``, ``cov`` (N, 3, 3) (front_angular.csv);
        ``"trajectory"``: ``t_ns``, ``px`` .. ``qw`` (trajectory_tum.txt, the integrated pose);
        ``"summary"``: counts, times, found noise and offsets, ``warnings`` and ``text`` (what
        twist-estimate prints).

    The GIL is released while the estimator runs.
    """
    if isinstance(path_or_sequence, Sequence):
        s = path_or_sequence
        return _twist.estimate_arrays(s.info, columns_of(s.events, _EVENT_NAMES, "Sequence.events"),
                                      columns_of(s.radar, _RADAR_NAMES, "Sequence.radar"),
                                      columns_of(s.imu, _IMU_NAMES, "Sequence.imu"), config, "Sequence(%s)" % s.path)
    return _twist.estimate_folder(os.fspath(path_or_sequence), config)


def estimator_config(config=None):
    """The full estimator configuration (the defaults with `config` read over them, as
    :func:`estimate` takes it) as YAML text with a comment per key, as
    ``twist-estimate --print-config`` prints it."""
    return _twist.estimator_config(config)


def radar_ego(points, doppler, snr_db=None, dims=3, noise=None, config=None, seed=1, plain_lsq=False):
    """The radar front-end on one scan: the radar's velocity v_S from its detections' Doppler.

    Model: a static point p_i seen from a radar moving with v_S has range rate
    d_i = -(p_i / |p_i|)^T v_S; RANSAC finds the static points, a weighted refit gives v_S and its
    covariance (twist/est/radar_ego.h).

    Args:
        points: (N, 3) detections in the radar frame (m).
        doppler: (N,) range rates (m/s, positive receding).
        snr_db: optional (N,) SNR (not used by the solver).
        dims: 3, or 2 for an automotive radar without elevation (solved in its x-y plane; v_S[2]
            is NaN).
        noise: dict of 1-sigma noise, keys ``range`` (m), ``azimuth``, ``elevation`` (rad),
            ``doppler`` (m/s); an absent ``doppler`` is unknown and found from the scan.
        config: the estimator's options as :func:`estimate` takes them (None, a YAML path or a
            dict); its ``radar`` section is used.
        seed: RANSAC seed (the pipeline uses its seed + the scan's index).
        plain_lsq: the baseline instead: least squares on every detection, no outlier rejection.

    Returns:
        dict: ``ok``, ``reason`` (why a scan was refused, e.g. too few inliers), ``v_S`` (3,),
        ``cov`` (3, 3), ``inlier`` (N,) bool, ``num_inliers``, ``iterations``,
        ``zero_velocity``, ``vz_observable``, ``condition``, ``chi2``, ``noise_scale``,
        ``doppler_sigma``, ``residual_scale``.

    Raises ValueError for bad input (a shape other than (N, 3), lengths that differ, NaN or
    inf, a negative noise) naming the argument and the index.
    """
    return _twist.radar_ego(points, doppler, snr_db, dims, noise, config, seed, plain_lsq)


class EventFrontEnd(_twist.EventFrontEnd):
    """The event front-end alone: events in time order -> w_B estimates at its output rate
    (SAE, plane fits, normal flow, angular velocity; twist/est/event_frontend.h).

    ``EventFrontEnd(camera, config=None)``: camera is a camera dict (``Sequence.camera``, or a
    :class:`Sequence`), config the estimator's options as :func:`estimate` takes them (its
    ``events`` section is used). Fed the events of an events-only sequence in any chunks, it gives
    the rows of estimate's ``front_angular``; given front_linear's rows with
    :meth:`set_linear_velocity` at their times, between the events before and after them, the
    rows of a run with the radar. ``feed`` releases the GIL: use one front-end from one thread.
    """

    def __init__(self, camera, config=None):
        """Makes the front-end; InputError for a bad calibration or bad options."""
        if isinstance(camera, Sequence):
            camera = camera.camera
        super().__init__(camera, config)

    def feed(self, events):
        """Adds events: a structured array (or dict) with fields t (int64 ns), x, y (px), p (1 / 0),
        in time order across calls; InputError for an event going back in time or outside the
        sensor."""
        c = columns_of(events, _EVENT_NAMES, "events")
        self.feed_columns(c["t"], c["x"], c["y"], c["p"])


def generate(scene="room", profile="flip", duration=2.0, seed=1, noise="none", peak_rate=None, out=None,
             scene_dir=None):
    """Writes a synthetic sequence folder, as ``twist-gen`` does (MuJoCo, rendered events, ray-cast
    radar, IMU, ground truth).

    Args:
        scene: ``room`` (small), ``urban``, ``indoor``, ``road``.
        profile: ``dji``, ``hand``, ``road``, ``flip``, ``spin``, ``lissajous``, ``random``.
        duration: seconds.
        seed: one seed for the trajectory and every noise.
        noise: ``"none"`` or ``"realistic"``.
        peak_rate: agile profiles' peak |w_B| (rad/s); None: the profile's default.
        out: the folder to write (required).
        scene_dir: folder of the MJCF scenes; None: this source tree's.

    Returns the folder's path (str). Raises ValueError / InputError for bad options.
    """
    if out is None:
        raise TypeError("generate: out (the sequence folder to write) is required")
    out = os.fspath(out)
    _twist.generate(scene, profile, float(duration), int(seed), noise, peak_rate, out,
                    "" if scene_dir is None else os.fspath(scene_dir))
    return out


def evaluate(seq, est, window_s=5.0, max_gap_factor=3.0):
    """twist-eval's metrics of an estimate against a sequence's ground truth, as a dict.

    Args:
        seq: a sequence folder or a :class:`Sequence` (its groundtruth is used).
        est: an estimate folder (twist-estimate's output) or :func:`estimate`'s dict.
        window_s: the aligned trajectory error's window (twist-eval --window).
        max_gap_factor: no interpolation across gaps longer than this x the median spacing.

    Returns:
        ``{"front": {...}, "back": {...}, "trajectory": {...}}`` with the keys of
        ``twist-eval --json`` (``lin_ave``, ``ang_ave``, ``lin_rmse``, ``ang_rmse``,
        ``lin_mean_error``, ``lin_coverage``, ..., ``coverage``, ``lin_nees``, ``lin_nees_dof``,
        ...), at full precision and NaN where the JSON says null, plus ``*_samples``,
        ``*_mean_abs_error`` and the NEES 95% intervals. A part the estimate lacks is absent.
    """
    if isinstance(seq, Sequence):
        if seq.groundtruth is None:
            raise InputError("%s: the sequence has no groundtruth: nothing to evaluate against" % seq.path)
        gt = seq.groundtruth
        seq = {n: gt[n] for n in gt.dtype.names}
    elif not isinstance(seq, dict):
        seq = os.fspath(seq)
    if not isinstance(est, dict):
        est = os.fspath(est)
    return _twist.evaluate(seq, est, float(window_s), float(max_gap_factor))

