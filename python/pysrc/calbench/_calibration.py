"""Calibration from arrays: one session (``calibrate``), several
(``calibrate_sessions``), a calibrated robot checked on another day
(``verify``), and measurement files read into arrays."""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from . import _calbench
from ._common import InputError, PathLike, _array, _call, _count, _num, _str
from ._robot import Robot


_RESIDUAL_DTYPE = np.dtype(
    [
        ("set", "U5"),
        ("line", "i8"),
        ("point", "i8"),
        ("before_mm", "f8"),
        ("after_mm", "f8"),
        ("ex_mm", "f8"),
        ("ey_mm", "f8"),
        ("ez_mm", "f8"),
    ]
)


@dataclass
class Calibration:
    """A calibrated robot and everything ``bench calibrate`` reports.

    ``report`` is ``report.json`` as a dict; ``parameters`` its parameter
    list (name, group, nominal, value, std, identified, t, dropped; SI);
    ``warnings`` its warnings; ``residuals`` a structured array of every
    measured point (set, line, point, before_mm, after_mm, ex_mm, ey_mm,
    ez_mm — ``pandas.DataFrame(cal.residuals)`` works); ``robot`` the
    calibrated robot."""

    _inner: Any = field(repr=False)
    report: dict = field(repr=False)

    @property
    def robot(self) -> Robot:
        """The calibrated robot (its forward kinematics predicts the
        measured points in the registered measuring frame)."""
        return Robot(self._inner.robot())

    @property
    def parameters(self) -> list[dict]:
        """Per parameter: name, group, nominal, value, std, identified, t,
        dropped (SI units)."""
        return self.report["parameters"]

    @property
    def warnings(self) -> list[dict]:
        """The report's warnings: kind, message and their data."""
        return self.report["warnings"]

    @property
    def residuals(self) -> np.ndarray:
        """Every measured point's error norms and components (mm)."""
        text = self._inner.outputs()["residuals.csv"]
        rows = list(csv.reader(io.StringIO(text)))[1:]
        out = np.empty(len(rows), dtype=_RESIDUAL_DTYPE)
        for i, r in enumerate(rows):
            out[i] = (r[0], int(r[1]), int(r[2]), *map(float, r[3:8]))
        return out

    def outputs(self) -> dict[str, str]:
        """The output set (file name → text) as ``bench calibrate`` writes it."""
        return dict(self._inner.outputs())

    def write(self, directory: PathLike) -> None:
        """Writes the output set into ``directory``, all or nothing."""
        _call(self._inner.write, os.fspath(directory))

    def __repr__(self) -> str:
        v = self.report.get("verification") or {}
        after = (v.get("after") or {}).get("rms_mm")
        return (
            f"Calibration(code={self.report['code']!r}, rank={self.report['rank']}, "
            f"identification_rms_mm={self.report['identification']['rms_mm']:.4f}, "
            f"verification_rms_mm={after if after is None else round(after, 4)})"
        )


_DEFAULTS: dict = json.loads(_calbench.calibrate_defaults())


def calibrate(
    robot: Robot,
    q: Any,
    points: Any,
    *,
    split: Optional[Any] = None,
    verify: Optional[Tuple[Any, Any]] = None,
    groups: Optional[str] = _DEFAULTS["groups"],
    auto_groups: str = _DEFAULTS["auto_groups"],
    select: str = _DEFAULTS["select"],
    significance: float = _DEFAULTS["significance"],
    sigma_mm: Optional[float] = _DEFAULTS["sigma_mm"],
    folds: int = _DEFAULTS["folds"],
    cv_groups: Optional[str] = _DEFAULTS["cv_groups"],
    approach: str = _DEFAULTS["approach"],
    outliers: str = _DEFAULTS["outliers"],
    outlier_threshold: float = _DEFAULTS["outlier_threshold"],
    plausible_deg: float = _DEFAULTS["plausible_deg"],
    plausible_mm: float = _DEFAULTS["plausible_mm"],
    rank_tolerance: float = _DEFAULTS["rank_tolerance"],
    allow_outside_limits: bool = _DEFAULTS["allow_outside_limits"],
    source: str = "arrays",
    verify_source: str = "verification arrays",
    length_unit: str = _DEFAULTS["length_unit"],
    angle_unit: str = _DEFAULTS["angle_unit"],
    urdf_root: str = _DEFAULTS["urdf_root"],
) -> Calibration:
    """Calibrates ``robot`` on measured points — ``bench calibrate`` from
    arrays, with the same options and defaults.

    q: (n, dof) joint values, rad / m, in the order the poses were visited
        (the approach-direction terms read the moves from it).
    points: (n, count, 3) measured positions, m; a point not measured at a
        pose is NaN in all three coordinates. A description of one point
        stands for all ``count``.
    split: n booleans, True for a verification pose (default: all identify).
    verify: (q, points) of further verification poses.
    groups: None (the default: chosen by the evidence among ``auto_groups``,
        docs/guide/calibrate.md "Which groups"), ``"auto"``, a code (``"00101"``) or names
        (``"kinematic,joint_elasticity"``).
    select, significance, sigma_mm (mm), folds, cv_groups, approach,
    outliers, outlier_threshold, plausible_deg (deg), plausible_mm (mm),
    rank_tolerance (µm per scale unit), allow_outside_limits: as the
    ``bench calibrate`` flags of the same names (``--help``).
    source: the data's name in messages (rows are numbered as the lines of
        a CSV with a header: row i is line i + 2); verify_source: the
        verification arrays' name.
    length_unit (m, mm), angle_unit (rad, deg): the units of the file the
        arrays were read from — the arrays themselves are SI; warnings
        quote joint values in these units (``bench calibrate
        --length-unit/--angle-unit``).
    urdf_root: the root of the written ``calibrated.urdf`` (URDF robots):
        ``"robot"`` (the file's own root; the registered base is in
        ``calibration.yaml``) or ``"measuring"`` (a ``measuring_frame`` link
        above it, so the URDF's FK is in the measuring frame, as
        ``cal.robot.forward``), as ``bench calibrate --urdf-root``.

    Returns a Calibration; raises InputError for bad input, CalibrationError
    when the identification refuses. Runs without the GIL.
    """
    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a calbench.Robot, got {type(robot).__name__}")
    qa, pa = _poses(robot, "", q, points)
    sa = _split_of("split", split, qa.shape[0])
    vq = vp = None
    if verify is not None:
        if not (isinstance(verify, (tuple, list)) and len(verify) == 2):
            raise InputError("verify: expected a pair (q, points)")
        vq = _array("verify[0]", verify[0], 2, f"(m, {robot.dof})")
        if vq.shape[1] != robot.dof:
            raise InputError(f"verify[0]: shape {vq.shape}, expected (m, {robot.dof})")
        vp = _array("verify[1]", verify[1], 3, f"({vq.shape[0]}, {pa.shape[1]}, 3)")
        if vp.shape != (vq.shape[0], pa.shape[1], 3):
            raise InputError(f"verify[1]: shape {vp.shape}, expected ({vq.shape[0]}, {pa.shape[1]}, 3)")
    settings = _settings(
        groups=groups,
        auto_groups=auto_groups,
        select=select,
        significance=significance,
        sigma_mm=sigma_mm,
        folds=folds,
        cv_groups=cv_groups,
        approach=approach,
        outliers=outliers,
        outlier_threshold=outlier_threshold,
        plausible_deg=plausible_deg,
        plausible_mm=plausible_mm,
        rank_tolerance=rank_tolerance,
        allow_outside_limits=allow_outside_limits,
        length_unit=length_unit,
        angle_unit=angle_unit,
        urdf_root=urdf_root,
    )
    inner = _call(_calbench.calibrate, robot._inner, qa, pa, sa, vq, vp, json.dumps(settings), source, verify_source)
    return Calibration(inner, json.loads(inner.report_json()))


def _settings(**kw: Any) -> dict:
    """The keywords checked for type (the library checks their values) as
    the settings JSON of the library (``CalibrateSettings``)."""
    strings = ("auto_groups", "select", "approach", "outliers", "length_unit", "angle_unit", "urdf_root")
    optional = ("groups", "cv_groups", "per_session")
    numbers = ("significance", "outlier_threshold", "plausible_deg", "plausible_mm", "rank_tolerance")
    out: dict = {}
    for k, v in kw.items():
        if k in strings:
            out[k] = _str(k, v)
        elif k in optional:
            out[k] = _str(k, v, optional=True)
        elif k in numbers:
            out[k] = _num(k, v)
        elif k == "sigma_mm":
            out[k] = _num(k, v, optional=True)
        elif k == "folds":
            out[k] = _count(k, v, least=2)
        elif k in ("allow_outside_limits", "shared_points"):
            out[k] = bool(v)
        else:
            raise TypeError(f"unknown setting {k}")
    return out



def load_measurements(
    robot: Robot,
    path: PathLike,
    length_unit: str = "m",
    angle_unit: str = "rad",
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reads a measurement CSV (docs/reference/file-formats.md, "Measurements, CSV") for ``robot``:
    returns ``(q, points, verification)`` — q (n, dof) in rad / m, points
    (n, count, 3) in m with NaN where a point was not measured, and n
    booleans (True where the ``split`` column says ``verif``). ``length_unit``
    (m, mm) and ``angle_unit`` (rad, deg) are the file's."""
    return _call(_calbench.load_measurements, robot._inner, os.fspath(path), length_unit, angle_unit)


def _split_of(name: str, split: Optional[Any], n: int) -> Optional[np.ndarray]:
    """A split argument: n booleans (True for a verification pose)."""
    if split is None:
        return None
    raw = np.asarray(split)
    if raw.dtype.kind not in "bui":
        raise TypeError(f"{name}: expected booleans (True for a verification pose), got {raw.dtype} values")
    sa = np.ascontiguousarray(raw.astype(bool))
    if sa.shape != (n,):
        raise InputError(f"{name}: shape {sa.shape}, expected ({n},)")
    return sa


def _poses(robot: Robot, name: str, q: Any, points: Any) -> Tuple[np.ndarray, np.ndarray]:
    """Joint values (n, dof) and points (n, count, 3) checked for shape."""
    qa = _array(f"{name}q", q, 2, f"(n, {robot.dof})")
    if qa.shape[1] != robot.dof:
        raise InputError(f"{name}q: shape {qa.shape}, expected (n, {robot.dof})")
    pa = _array(f"{name}points", points, 3, f"({qa.shape[0]}, count, 3)")
    if pa.shape[0] != qa.shape[0] or pa.shape[2] != 3:
        raise InputError(f"{name}points: shape {pa.shape}, expected ({qa.shape[0]}, count, 3)")
    return qa, pa


@dataclass
class SessionsCalibration:
    """A robot calibrated on several measuring sessions (``bench calibrate``
    with several ``--data``): ``report`` is its ``report.json`` as a dict
    (per session its data, identification and verification errors)."""

    _inner: Any = field(repr=False)
    report: dict = field(repr=False)

    def outputs(self) -> dict[str, str]:
        """The output set (file name → text): report.json, report.md,
        calibrated.toml."""
        return dict(self._inner.outputs())

    def write(self, directory: PathLike) -> None:
        """Writes the output set into ``directory``, all or nothing."""
        _call(self._inner.write, os.fspath(directory))

    def __repr__(self) -> str:
        return (
            f"SessionsCalibration(sessions={len(self.report['sessions'])}, rank={self.report['rank']}, "
            f"sigma_hat_mm={self.report['sigma_hat_mm']:.4f})"
        )


def calibrate_sessions(
    robot: Robot,
    sessions: Sequence[Tuple[Any, ...]],
    *,
    names: Optional[Sequence[str]] = None,
    groups: Optional[str] = _DEFAULTS["groups"],
    select: str = _DEFAULTS["select"],
    significance: float = _DEFAULTS["significance"],
    sigma_mm: Optional[float] = _DEFAULTS["sigma_mm"],
    approach: str = _DEFAULTS["approach"],
    plausible_deg: float = _DEFAULTS["plausible_deg"],
    plausible_mm: float = _DEFAULTS["plausible_mm"],
    rank_tolerance: float = _DEFAULTS["rank_tolerance"],
    shared_points: bool = _DEFAULTS["shared_points"],
    per_session: Optional[str] = _DEFAULTS["per_session"],
    allow_outside_limits: bool = _DEFAULTS["allow_outside_limits"],
    length_unit: str = _DEFAULTS["length_unit"],
    angle_unit: str = _DEFAULTS["angle_unit"],
) -> SessionsCalibration:
    """Calibrates ``robot`` on several measuring sessions at once — ``bench
    calibrate --data a.csv --data b.csv`` from arrays: the robot shared,
    each session with its own measuring frame (and its own measured points
    unless ``shared_points``; ``per_session="offsets"``: every session
    beyond the first its own joint zero offsets).

    sessions: a sequence of ``(q, points)`` or ``(q, points, split)``, each
        as ``calibrate``'s arguments of the same names.
    names: each session's name in messages and the report (default
        ``session 1``, ``session 2``, …).
    groups: a code or group names (default: kinematic; ``auto`` is refused:
        the pooled fit's evidence is not computed). The other keywords are
        ``calibrate``'s.

    Returns a SessionsCalibration; raises InputError for bad input,
    CalibrationError when the identification refuses. Runs without the GIL.
    """
    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a calbench.Robot, got {type(robot).__name__}")
    if isinstance(sessions, (str, bytes)) or not isinstance(sessions, Sequence):
        raise TypeError("sessions: expected a sequence of (q, points[, split])")
    if names is None:
        names = [f"session {k + 1}" for k in range(len(sessions))]
    if len(names) != len(sessions):
        raise InputError(f"names: {len(names)} names for {len(sessions)} sessions")
    parts = []
    for k, s in enumerate(sessions):
        if not (isinstance(s, (tuple, list)) and len(s) in (2, 3)):
            raise InputError(f"sessions[{k}]: expected (q, points) or (q, points, split)")
        qa, pa = _poses(robot, f"sessions[{k}]: ", s[0], s[1])
        sa = _split_of(f"sessions[{k}]: split", s[2] if len(s) == 3 else None, qa.shape[0])
        parts.append((qa, pa, sa))
    settings = _settings(
        groups=groups,
        select=select,
        significance=significance,
        sigma_mm=sigma_mm,
        approach=approach,
        plausible_deg=plausible_deg,
        plausible_mm=plausible_mm,
        rank_tolerance=rank_tolerance,
        shared_points=shared_points,
        per_session=per_session,
        allow_outside_limits=allow_outside_limits,
        length_unit=length_unit,
        angle_unit=angle_unit,
    )
    inner = _call(_calbench.calibrate_sessions, robot._inner, parts, [str(n) for n in names], json.dumps(settings))
    return SessionsCalibration(inner, json.loads(inner.report_json()))


_VERIFY_DEFAULTS: dict = json.loads(_calbench.verify_defaults())


@dataclass
class Verification:
    """A calibrated robot checked on new measurements (``bench verify``):
    ``report`` is its ``report.json`` as a dict — the calibrated (and
    nominal) errors after re-registering the base frame and points, and the
    drift test of every joint's zero offset."""

    _inner: Any = field(repr=False)
    report: dict = field(repr=False)

    @property
    def drifted(self) -> list[str]:
        """The joints whose zero offset the drift test flags."""
        return [d["joint"] for d in self.report["drift"] if d["flagged"]]

    def outputs(self) -> dict[str, str]:
        """The output set (file name → text): report.json, report.md,
        residuals.csv."""
        return dict(self._inner.outputs())

    def write(self, directory: PathLike) -> None:
        """Writes the output set into ``directory``, all or nothing."""
        _call(self._inner.write, os.fspath(directory))

    def __repr__(self) -> str:
        c = self.report["calibrated"]
        return f"Verification(poses={c['poses']}, rms_mm={c['rms_mm']:.4f}, drifted={self.drifted})"


def verify(
    calibrated: Union[Robot, Calibration],
    q: Any,
    points: Any,
    *,
    nominal: Optional[Robot] = None,
    source: str = "arrays",
    allow_outside_limits: bool = _VERIFY_DEFAULTS["allow_outside_limits"],
    length_unit: str = _VERIFY_DEFAULTS["length_unit"],
    angle_unit: str = _VERIFY_DEFAULTS["angle_unit"],
) -> Verification:
    """Verifies a calibrated robot on new measurements — ``bench verify``
    from arrays: its base frame and measured points re-registered, nothing
    else fitted, every pose used.

    calibrated: a Calibration, or its robot (``Robot.from_calibrated`` reads
        a ``bench calibrate`` output directory).
    q, points: as ``calibrate``'s (the calibrated robot's points).
    nominal: the nominal robot, measured the same way for comparison.
    source: the data's name in messages; length_unit, angle_unit: the units
        of the file the arrays came from (messages quote joint values in them).

    Returns a Verification; raises InputError for bad input.
    """
    if isinstance(calibrated, Calibration):
        calibrated = calibrated.robot
    if not isinstance(calibrated, Robot):
        raise TypeError(f"calibrated: expected a calbench.Robot or Calibration, got {type(calibrated).__name__}")
    if nominal is not None and not isinstance(nominal, Robot):
        raise TypeError(f"nominal: expected a calbench.Robot, got {type(nominal).__name__}")
    qa, pa = _poses(calibrated, "", q, points)
    inner = _call(
        _calbench.verify,
        calibrated._inner,
        qa,
        pa,
        None if nominal is None else nominal._inner,
        _str("source", source),
        bool(allow_outside_limits),
        _str("length_unit", length_unit),
        _str("angle_unit", angle_unit),
    )
    return Verification(inner, json.loads(inner.report_json()))
