"""calbench: robot calibration from arrays.

The Python face of the calbench library (Duelen & Schröer, "Robot
calibration — method and results", 1991, and beyond): load a robot
description (URDF or calbench's polygon-model TOML), give joint values and
measured points as numpy arrays, calibrate, predict. Every call goes through
the same library functions as ``bench calibrate``, so the numbers are the
command line's, bit for bit.

Units are SI everywhere: joint values in rad (revolute) or m (prismatic),
positions in m, in the measuring instrument's frame. ``load_measurements``
converts a CSV in mm or degrees like ``bench calibrate`` does.

    import calbench
    robot = calbench.Robot.from_urdf("kr150_like.urdf")
    q, points, verif = calbench.load_measurements(robot, "six_axis_200.csv")
    cal = calbench.calibrate(robot, q, points, split=verif)
    print(cal.report["verification"]["after"]["rms_mm"])
"""

from __future__ import annotations

from . import _calbench
from ._bench import (
    STUDY_STAGES,
    BenchResult,
    CheckResult,
    Initialised,
    Plan,
    Simulation,
    StudyResult,
    check,
    init_scenario,
    merge,
    plan,
    run,
    simulate,
    study,
)
from ._calibration import (
    Calibration,
    SessionsCalibration,
    Verification,
    calibrate,
    calibrate_sessions,
    load_measurements,
    verify,
)
from ._common import CalibrationError, Error, InputError, MissingFileError, PathLike
from ._robot import MAX_POINTS, Robot

__all__ = [
    "Robot",
    "Calibration",
    "calibrate",
    "SessionsCalibration",
    "calibrate_sessions",
    "Verification",
    "verify",
    "load_measurements",
    "simulate",
    "Simulation",
    "init_scenario",
    "Initialised",
    "plan",
    "Plan",
    "run",
    "BenchResult",
    "merge",
    "study",
    "StudyResult",
    "STUDY_STAGES",
    "check",
    "CheckResult",
    "Error",
    "InputError",
    "MissingFileError",
    "CalibrationError",
    "MAX_POINTS",
    "PathLike",
    "__version__",
]

__version__: str = _calbench.__version__
