"""A sequence folder (DESIGN section 4) in memory: structured numpy arrays and dicts."""

import os

from . import _twist

# The files' columns and types (events.h5: t int64 ns, x, y uint16, p uint8 1 / 0).
EVENT_FIELDS = [("t", "<i8"), ("x", "<u2"), ("y", "<u2"), ("p", "u1")]
RADAR_FIELDS = [("t_ns", "<i8"), ("radar", "<i8"), ("x", "<f8"), ("y", "<f8"), ("z", "<f8"),
                ("doppler", "<f8"), ("snr_db", "<f8")]
GROUNDTRUTH_FIELDS = [("t_ns", "<i8")] + [(k, "<f8") for k in
                                          ("px", "py", "pz", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz")]
IMU_FIELDS = [("t_ns", "<i8")] + [(k, "<f8") for k in ("wx", "wy", "wz", "ax", "ay", "az")]


def structured(columns, fields):
    """A structured numpy array with `fields` [(name, dtype)] from a dict of equal-length columns
    (None stays None)."""
    if columns is None:
        return None
    import numpy as np

    names = [f[0] for f in fields]
    out = np.empty(len(columns[names[0]]), dtype=fields)
    for n in names:
        out[n] = columns[n]
    return out


def columns_of(array, names, what):
    """The named fields of a structured array (or a dict of arrays) as a dict of arrays, for the
    C++ side; KeyError naming `what` and the missing field."""
    if array is None:
        return None
    present = array.dtype.names if hasattr(array, "dtype") and array.dtype.names else list(array.keys())
    missing = [n for n in names if n not in present]
    if missing:
        raise KeyError("%s has no field %s (fields: %s)" % (what, ", ".join(missing), ", ".join(present or [])))
    return {n: array[n] for n in names}


class Sequence:
    """A sequence folder read into memory by :func:`read_sequence`.

    Attributes:
        path: the folder.
        events: structured array, fields ``t`` (int64 ns), ``x``, ``y`` (uint16 px), ``p`` (uint8,
            1 brighter / 0 darker), time-sorted; None without an event file.
        radar: structured array, one row per detection as radar.csv: ``t_ns``, ``radar`` (index
            into ``radars``), ``x``, ``y``, ``z`` (m, radar frame), ``doppler`` (m/s), ``snr_db``
            (NaN when unknown); None without radar.csv.
        groundtruth: structured array with groundtruth.csv's columns (``t_ns``, ``px`` .. ``qw``
            T_W_B, ``vx`` .. ``wz`` v_B and w_B); None when absent.
        imu: structured array with imu.csv's columns (``t_ns``, ``wx`` .. ``az``); None when absent.
        info: everything sequence.yaml holds, as a dict (format, duration_ns, seed, scene, profile,
            camera, radars, imu).
        camera: ``info["camera"]`` (a dict, None without a camera).
        radars: ``info["radars"]`` (a list of dicts).
        files: the files read, by part (None for an absent part).

    :func:`twist.estimate` runs on the arrays and the info as they are now, so a filtered copy
    (``seq.events = seq.events[seq.events["t"] < t1]``) is estimated as such.
    """

    def __init__(self, path, info, events=None, radar=None, groundtruth=None, imu=None, files=None):
        """Makes a sequence from its parts (read_sequence's job; see the class for them)."""
        self.path = path
        self.info = info
        self.events = events
        self.radar = radar
        self.groundtruth = groundtruth
        self.imu = imu
        self.files = files or {}

    @property
    def camera(self):
        """The camera calibration dict (sequence.yaml's ``camera:``), None without one."""
        return self.info.get("camera")

    @property
    def radars(self):
        """The radars' calibration dicts (sequence.yaml's ``radars:``), in index order."""
        return self.info.get("radars") or []

    def __repr__(self):
        """Sizes of the parts."""
        def n(a):
            return "none" if a is None else str(len(a))

        return "Sequence(%r: %s events, %s radar detections, %s ground-truth, %s imu samples)" % (
            self.path, n(self.events), n(self.radar), n(self.groundtruth), n(self.imu))


def read_sequence(path):
    """Reads a sequence folder with twist's C++ readers (which validate every row).

    Returns a :class:`Sequence` with ``.events``, ``.radar``, ``.groundtruth``, ``.imu`` as numpy
    structured arrays and ``.info`` / ``.camera`` / ``.radars`` as dicts. Raises
    :class:`twist.InputError` (a ValueError) naming the file, the line or HDF5 dataset and index,
    and the problem, for a missing sequence.yaml or any bad row.
    """
    c = _twist.read_sequence_columns(os.fspath(path))
    return Sequence(c["path"], c["info"],
                    events=structured(c["events"], EVENT_FIELDS),
                    radar=structured(c["radar"], RADAR_FIELDS),
                    groundtruth=structured(c["groundtruth"], GROUNDTRUTH_FIELDS),
                    imu=structured(c["imu"], IMU_FIELDS),
                    files=c["files"])
