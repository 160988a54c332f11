"""twist: the twist estimator (4-D radar Doppler + event camera) from Python.

Read a sequence folder into numpy arrays, run the estimator on it (the same numbers as
``twist-estimate``), run the front-ends one at a time, generate synthetic sequences and score
an estimate (the metrics of ``twist-eval``)::

    import twist
    seq = twist.read_sequence("SEQ")          # .events, .radar, .groundtruth, .imu, .camera, ...
    est = twist.estimate(seq)                  # est["twist"]["vx"], ..., est["twist"]["cov"]
    print(twist.evaluate(seq, est)["back"]["lin_ave"])

Bad input raises ``twist.InputError`` (a ``ValueError``) with the C++ readers' message:
the file, the line (or HDF5 dataset and index) and the problem. numpy is imported when the
first array is made, so ``import twist`` works in an interpreter without it.
"""

from . import _twist
from ._twist import InputError
from ._sequence import Sequence, read_sequence
from ._estimator import EventFrontEnd, estimate, estimator_config, radar_ego

__all__ = ["InputError", "Sequence", "read_sequence", "estimate", "estimator_config", "radar_ego", "EventFrontEnd"]

# Built only with the simulator (TWIST_BUILD_SIM) and the evaluation tools (TWIST_BUILD_BENCH).
if hasattr(_twist, "generate"):
    from ._estimator import generate  # noqa: F401

    __all__.append("generate")
if hasattr(_twist, "evaluate"):
    from ._estimator import evaluate  # noqa: F401

    __all__.append("evaluate")
