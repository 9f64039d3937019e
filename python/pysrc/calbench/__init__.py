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

import csv
import io
import json
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, Tuple, Union

import numpy as np

from . import _calbench

__all__ = [
    "Robot",
    "Calibration",
    "calibrate",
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
    "__version__",
]

__version__: str = _calbench.__version__

PathLike = Union[str, "os.PathLike[str]"]


class Error(Exception):
    """Base class of calbench's errors; the message is the command line's
    one-line message (naming the file, key, line or argument)."""


class InputError(Error, ValueError):
    """A description, data file, setting or array that is wrong."""


class MissingFileError(Error, FileNotFoundError):
    """A file that does not exist."""


class CalibrationError(Error):
    """The identification refused (e.g. a correction 10× implausible): no
    calibrated robot."""


_KINDS = {
    "input": InputError,
    "missing_file": MissingFileError,
    "calibration": CalibrationError,
}


def _call(f: Any, *args: Any) -> Any:
    """``f(*args)`` with the extension's errors raised as the package's."""
    try:
        return f(*args)
    except _calbench.CalbenchError as e:
        kind, message = e.args if len(e.args) == 2 else ("error", str(e))
        raise _KINDS.get(kind, Error)(message) from None


def _array(name: str, value: Any, ndim: int, shape: str) -> np.ndarray:
    """`value` as a float64 C-contiguous array of `ndim` dimensions (no copy
    when it already is one); lists, integer arrays and strided views are
    converted, float32, complex and non-numeric input are errors."""
    a = np.asarray(value)
    if a.dtype.kind not in "fiub" or (a.dtype.kind == "f" and a.dtype != np.float64):
        raise InputError(
            f"{name}: dtype {a.dtype}, expected float64 (shape {shape}); "
            "calbench computes in float64 and does not convert lower precision silently"
        )
    if a.ndim != ndim:
        raise InputError(f"{name}: shape {a.shape}, expected {shape}")
    if a.size == 0:
        raise InputError(f"{name}: empty, expected {shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


#: Most measured points a robot may be given (``Robot.with_points``).
MAX_POINTS = 10_000


class Robot:
    """A robot: its calibration model and parameter values (the
    description's nominal values, or a calibration's)."""

    def __init__(self, inner: Any) -> None:
        self._inner = inner

    @staticmethod
    def from_urdf(path: PathLike, root: Optional[str] = None, tip: Optional[str] = None) -> "Robot":
        """The chain of a URDF from link ``root`` (default its root) to
        ``tip`` (default the only leaf), one measured point at the tip."""
        return Robot(_call(_calbench.Robot.load, os.fspath(path), root, tip))

    @staticmethod
    def from_toml(path: PathLike) -> "Robot":
        """A polygon-model TOML (README, "Robot description, TOML")."""
        return Robot(_call(_calbench.Robot.load, os.fspath(path), None, None))

    @property
    def joint_names(self) -> list[str]:
        """Joint names, base to tip."""
        return list(self._inner.joint_names)

    @property
    def point_names(self) -> list[str]:
        """Measured-point names."""
        return list(self._inner.point_names)

    @property
    def dof(self) -> int:
        """Number of joints."""
        return int(self._inner.dof)

    def with_points(self, count: int) -> "Robot":
        """The robot with ``count`` measured points (a description of one
        point stands for all of them)."""
        n = _count("count", count, least=1)
        if n > MAX_POINTS:
            raise ValueError(f"count: at most {MAX_POINTS} measured points, got {n}")
        return Robot(_call(self._inner.with_points, n))

    def forward(self, q: Any, directions: Optional[Any] = None) -> np.ndarray:
        """Positions (m) of every measured point at each pose: ``q`` of shape
        (n, dof) in rad / m gives (n, points, 3), in the measuring frame (the
        description's base, or a calibration's registered frame); the
        non-geometric parameters act as in the identification, the
        approach-direction terms on ``directions`` ((n, dof) signs of each
        joint's last move before the pose: −1, 0, +1), by default the moves
        in the rows' order, as ``calibrate`` reads them."""
        qa = _array("q", q, 2, f"(n, {self.dof})")
        if qa.shape[1] != self.dof:
            raise InputError(f"q: shape {qa.shape}, expected (n, {self.dof})")
        da = None
        if directions is not None:
            da = _array("directions", directions, 2, f"{qa.shape}")
            if da.shape != qa.shape:
                raise InputError(f"directions: shape {da.shape}, expected {qa.shape}")
        return _call(self._inner.forward, qa, da)

    def write_toml(self, path: PathLike) -> None:
        """Writes the polygon-model TOML (``bench describe``)."""
        with open(path, "w", encoding="utf-8") as f:
            f.write(self._inner.toml_string())

    def write_urdf(self, path: PathLike, root: Optional[str] = None) -> None:
        """Writes a URDF of the geometry at the robot's parameter values,
        rooted at the robot's root link (``root="robot"``: the registered
        base is not in it) or at a ``measuring_frame`` link above it
        (``root="measuring"``: its forward kinematics are ``forward``'s);
        by default as the calibration's ``urdf_root`` said (``robot``)."""
        text = _call(self._inner.urdf_string, root)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)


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


def _str(name: str, v: Any, optional: bool = False) -> Optional[str]:
    """A keyword that must be a string (None where ``optional``)."""
    if v is None and optional:
        return None
    if not isinstance(v, str):
        raise TypeError(f"{name}: expected a string, got {type(v).__name__} {v!r}")
    return v


def _num(name: str, v: Any, positive: bool = False, optional: bool = False) -> Optional[float]:
    """A keyword that must be a finite number (> 0 where ``positive``)."""
    if v is None and optional:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {type(v).__name__} {v!r}")
    f = float(v)
    if not np.isfinite(f) or (positive and f <= 0):
        raise ValueError(f"{name}: expected a finite{' positive' if positive else ''} number, got {f}")
    return f


def _count(name: str, v: Any, least: int = 0, optional: bool = False) -> Optional[int]:
    """A keyword that must be a whole number ≥ ``least``."""
    if v is None and optional:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{name}: expected a whole number, got {type(v).__name__} {v!r}")
    if int(v) < least:
        raise ValueError(f"{name}: expected at least {least}, got {int(v)}")
    return int(v)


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
    allow_outside_limits: bool = False,
    source: str = "arrays",
    verify_source: str = "verification arrays",
    length_unit: str = "m",
    angle_unit: str = "rad",
    urdf_root: str = "robot",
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
        README "Which groups"), ``"auto"``, a code (``"00101"``) or names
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
    qa = _array("q", q, 2, f"(n, {robot.dof})")
    if qa.shape[1] != robot.dof:
        raise InputError(f"q: shape {qa.shape}, expected (n, {robot.dof})")
    pa = _array("points", points, 3, f"({qa.shape[0]}, count, 3)")
    if pa.shape[0] != qa.shape[0] or pa.shape[2] != 3:
        raise InputError(f"points: shape {pa.shape}, expected ({qa.shape[0]}, count, 3)")
    sa = None
    if split is not None:
        raw = np.asarray(split)
        if raw.dtype.kind not in "bui":
            raise TypeError(f"split: expected booleans (True for a verification pose), got {raw.dtype} values")
        sa = np.ascontiguousarray(raw.astype(bool))
        if sa.shape != (qa.shape[0],):
            raise InputError(f"split: shape {sa.shape}, expected ({qa.shape[0]},)")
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
    settings = dict(
        groups=_str("groups", groups, optional=True),
        auto_groups=_str("auto_groups", auto_groups),
        select=_str("select", select),
        significance=_num("significance", significance),
        sigma_mm=_num("sigma_mm", sigma_mm, optional=True),
        folds=_count("folds", folds, least=2),
        cv_groups=_str("cv_groups", cv_groups, optional=True),
        approach=_str("approach", approach),
        outliers=_str("outliers", outliers),
        outlier_threshold=_num("outlier_threshold", outlier_threshold),
        plausible_deg=_num("plausible_deg", plausible_deg),
        plausible_mm=_num("plausible_mm", plausible_mm),
        rank_tolerance=_num("rank_tolerance", rank_tolerance),
    )
    inner = _call(
        _calbench.calibrate,
        robot._inner, qa, pa, sa, vq, vp, json.dumps(settings), bool(allow_outside_limits), source,
        verify_source, length_unit, angle_unit, urdf_root,
    )
    return Calibration(inner, json.loads(inner.report_json()))


def load_measurements(
    robot: Robot,
    path: PathLike,
    length_unit: str = "m",
    angle_unit: str = "rad",
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reads a measurement CSV (README, "Measurements, CSV") for ``robot``:
    returns ``(q, points, verification)`` — q (n, dof) in rad / m, points
    (n, count, 3) in m with NaN where a point was not measured, and n
    booleans (True where the ``split`` column says ``verif``). ``length_unit``
    (m, mm) and ``angle_unit`` (rad, deg) are the file's."""
    return _call(_calbench.load_measurements, robot._inner, os.fspath(path), length_unit, angle_unit)


@dataclass
class Simulation:
    """A simulated data set (``bench simulate``): the scenario's nominal
    ``robot`` (what the controller knows), ``q`` (n, dof), ``points``
    (n, count, 3) m with NaN where not measured, ``verification`` (n
    booleans), the ``dropped`` poses' messages and the ``seed`` used."""

    robot: Robot
    q: np.ndarray
    points: np.ndarray
    verification: np.ndarray
    dropped: list
    seed: int


def simulate(
    scenario: PathLike,
    poses: int = _calbench.simulate_default_poses(),
    verif: int = 0,
    robot: int = 0,
    session: int = 1,
    seed: Optional[int] = None,
) -> Simulation:
    """Simulates Monte-Carlo robot ``robot`` of a bench scenario measured by
    its virtual instrument: ``poses`` identification and ``verif``
    verification poses in measuring session ``session`` (1-based; the same
    robot, the instrument set up anew), with ``seed`` instead of the
    scenario's. The numbers are those of the CSV ``bench simulate`` writes
    (to 1e-12 rad / 1 nm). Runs without the GIL."""
    r, q, p, v, dropped, used = _call(
        _calbench.simulate, os.fspath(scenario), int(poses), int(verif), int(robot), int(session), seed
    )
    return Simulation(Robot(r), q, p, v, list(dropped), int(used))


@dataclass(frozen=True)
class Initialised:
    """What :func:`init_scenario` wrote: the files (in ``out``), the notes on
    what it derived, and the warnings the scenario raises before any work."""

    files: list[str]
    notes: list[str]
    warnings: list[str]


def init_scenario(
    robot: PathLike,
    out: PathLike,
    root: Optional[str] = None,
    tip: Optional[str] = None,
    instrument: str = "theodolites",
    noise: Optional[float] = None,
    tool: Optional[Sequence[float]] = None,
    payload_kg: Optional[float] = None,
    truth_from: Optional[PathLike] = None,
) -> Initialised:
    """``bench init``: writes ``scenario.toml`` and ``robot.toml`` (with
    ``truth_from``, a ``bench calibrate`` output directory, also
    ``truth.toml`` and ``poses.csv``) for the robot description ``robot``
    into ``out``, all or nothing; ``instrument`` is ``theodolites``,
    ``tracker`` or ``mocap``, ``noise`` its noise in its unit (″; mm),
    ``tool`` the tool point X, Y, Z (m) in the tip link's frame. Every
    derived value carries its source as a comment (docs/DESIGN.md §4.2–4.3)."""
    if tool is not None:
        t = [float(v) for v in tool]
        if len(t) != 3:
            raise ValueError(f"tool: give three numbers X, Y, Z (m), got {len(t)}")
        tool = t
    files, notes, warnings = _call(
        _calbench.init_scenario,
        os.fspath(robot),
        os.fspath(out),
        root,
        tip,
        str(instrument),
        None if noise is None else float(noise),
        tool,
        None if payload_kg is None else float(payload_kg),
        None if truth_from is None else os.fspath(truth_from),
    )
    return Initialised(list(files), list(notes), list(warnings))


@dataclass(frozen=True)
class Plan:
    """What :func:`plan` made: the files (name → text, as ``bench plan``
    writes them), per code ``(code, mean_mm, (lo, hi) 95 % interval, (lo,
    hi) another sample's 95 % interval, robots)``, and the travel time of
    the identification poses against nearest neighbour (s)."""

    files: dict[str, str]
    predictions: list[tuple[str, float, tuple[float, float], tuple[float, float], int]]
    travel_s: float
    travel_nearest_s: float


def plan(
    scenario: PathLike,
    out: Optional[PathLike] = None,
    *,
    poses: Optional[int] = None,
    margin_m: float = 0.05,
    robots: int = 8,
    dwell_s: Optional[float] = None,
    length_unit: str = "m",
    angle_unit: str = "rad",
) -> Plan:
    """``bench plan``: the measurement plan of ``scenario`` for the real
    cell — its poses in a short order with balanced approach directions,
    every move clear of ``margin_m`` (m), and what this exact plan predicts
    per code over ``robots`` (≥ 8) simulated robots; written into ``out``
    (``poses.csv``, ``plan.md``, ``plan.svg``, all or nothing) when given
    (README, "From the bench to the real cell")."""
    n = _count("poses", poses, least=1, optional=True)
    m = _num("margin_m", margin_m)
    if m is not None and m < 0:
        raise ValueError(f"margin_m: a margin is a length ≥ 0 (m), got {margin_m!r}")
    r = _count("robots", robots, least=8)
    d = _num("dwell_s", dwell_s, optional=True)
    if d is not None and d < 0:
        raise ValueError(f"dwell_s: seconds ≥ 0, got {dwell_s!r}")
    files, codes, travel, nearest = _call(
        _calbench.plan,
        os.fspath(scenario),
        None if out is None else os.fspath(out),
        n,
        m,
        r,
        d,
        _str("length_unit", length_unit),
        _str("angle_unit", angle_unit),
    )
    return Plan(
        {name: text for name, text in files},
        [(c, mean, tuple(ci), tuple(nx), k) for c, mean, ci, nx, k in codes],
        travel,
        nearest,
    )


class _Progress:
    """The default progress display: a tqdm bar per job (its robots, or the
    last stage finished) when tqdm is installed, else one line per step on
    stderr when it is a terminal (nothing otherwise)."""

    def __init__(self) -> None:
        try:
            from tqdm.auto import tqdm  # type: ignore[import-not-found]
        except ImportError:
            tqdm = None
        self._tqdm = tqdm
        self._bars: dict = {}

    def __call__(self, job: str, stage: str, done: int, total: int) -> None:
        if self._tqdm is not None:
            bar = self._bars.get(job)
            if bar is None:
                bar = self._bars[job] = self._tqdm(total=total, desc=job, leave=False)
            if total > 1:
                bar.total = total
                bar.n = done
                bar.set_description(f"{job}: {stage}", refresh=False)
                bar.refresh()
            else:
                bar.set_description(f"{job}: {stage} done")
        elif sys.stderr.isatty():
            end = "\n" if done >= total else ""
            sys.stderr.write(f"\r{job}: {stage} {done}/{total}{end}")
            sys.stderr.flush()

    def close(self) -> None:
        for bar in self._bars.values():
            bar.close()


ProgressCallback = Callable[[str, str, int, int], Any]


def _watch(progress: Union[bool, None, ProgressCallback], f: Any, *args: Any) -> Any:
    """``f(*args, callback)``: the long call with the progress display the
    ``progress`` argument asks for (True: tqdm or stderr lines, False/None:
    none, a callable: it), closed however the call ends."""
    if progress is True:
        shown = _Progress()
        try:
            return _call(f, *args, shown)
        finally:
            shown.close()
    if progress is None or progress is False:
        return _call(f, *args, None)
    if not callable(progress):
        raise InputError(f"progress: expected True, False or a callable, got {type(progress).__name__}")
    return _call(f, *args, progress)


class BenchResult:
    """One scenario of a ``run`` (``bench run``) or a ``merge``: its
    ``scenario`` name, the directory ``out`` its outputs were written into
    (None if not written), its ``summary`` (the dict of ``summary.json``)
    and ``table``, the accuracy table as a list of row dicts
    (``pandas.DataFrame(r.table)`` works), in mm."""

    def __init__(self, inner: Any) -> None:
        self._inner = inner
        self.scenario: str = inner.scenario
        self.out: Optional[Path] = None if inner.out is None else Path(inner.out)
        self.summary: dict = json.loads(inner.summary_json())
        self.table: list = list(self.summary["rows"])

    def outputs(self) -> dict[str, str]:
        """The run's files (file name → text), as ``bench run`` writes them."""
        return dict(_call(self._inner.outputs))

    def write(self, directory: PathLike) -> None:
        """Writes the run's files into ``directory``, all or nothing."""
        _call(self._inner.write, os.fspath(directory))

    def __repr__(self) -> str:
        out = None if self.out is None else str(self.out)
        return f"BenchResult({self.scenario!r}, {len(self.table)} codes, out={out!r})"


def run(
    scenarios: Any,
    robots: Optional[int] = None,
    plans: Optional[int] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    select: Optional[str] = None,
    *,
    shard: Optional[str] = None,
    resume: bool = False,
    plan_cache: bool = True,
    progress: Union[bool, None, ProgressCallback] = True,
) -> list:
    """Runs bench scenarios or campaign files (``bench run``; one path or a
    list) on one pool and writes each one's outputs as the command does
    (``out``, default ``results/<name>``; with several inputs, the
    directory that holds one per input). ``robots``, ``plans`` and
    ``select`` override the scenario's; ``threads`` defaults to all cores;
    ``shard="I/N"`` runs only robots r with r mod N = I and writes their raw
    rows for :func:`merge` (``--shard``; nothing is returned for it);
    ``resume`` continues an interrupted run (``--resume``); ``plan_cache``
    reads and keeps the pose plans as the command does (``--no-plan-cache``
    is ``plan_cache=False``).

    ``progress``: True (default) shows a tqdm bar when tqdm is installed
    (else a line on a terminal's stderr); False shows nothing; a callable
    ``progress(job, stage, done, total)`` is called after each robot.

    Runs on a worker thread without the GIL. Ctrl-C (or an exception from
    ``progress``) stops it before the next robot: the exception is raised
    and nothing is written — no output, no progress (with ``resume``, the
    finished robots stay for the next resume).

    Returns a :class:`BenchResult` per scenario (a campaign's cells in
    order; none for a shard)."""
    if isinstance(scenarios, (str, os.PathLike)):
        scenarios = [scenarios]
    paths = [os.fspath(p) for p in scenarios]
    done = _watch(
        progress, _calbench.run, paths, _count("robots", robots, 1, optional=True),
        _count("plans", plans, 1, optional=True), _count("threads", threads, 1, optional=True),
        None if out is None else os.fspath(out), select, shard, bool(resume), bool(plan_cache),
    )
    return [BenchResult(r) for r in done]


def merge(dirs: Sequence[PathLike], out: Optional[PathLike] = None) -> BenchResult:
    """Merges the shard directories of one scenario's sharded run (``bench
    merge``): the same results as one process running every robot; written
    into ``out`` when given (all or nothing)."""
    if isinstance(dirs, (str, os.PathLike)):
        dirs = [dirs]
    paths = [os.fspath(d) for d in dirs]
    return BenchResult(_call(_calbench.merge, paths, None if out is None else os.fspath(out)))


STUDY_STAGES: Tuple[str, ...] = tuple(_calbench.study_stages())
"""The stages of a study, in order (the ``stage`` its progress reports)."""


class StudyResult:
    """A study of a scenario (``bench study``): ``data`` is ``study.json``
    as a dict (identifiability per code, the pose and noise sweeps, the
    recommended pose count, the spread diagnosis; lengths in mm or µm as
    named); ``outputs()`` every file; ``write(dir)`` writes them."""

    def __init__(self, inner: Any) -> None:
        self._inner = inner
        self.data: dict = json.loads(inner.outputs()["study.json"])

    @property
    def recommended_poses(self) -> Optional[int]:
        """The smallest D-optimal pose count that reaches the target."""
        return self.data["recommended_poses"]

    def outputs(self) -> dict[str, str]:
        """The study's files (file name → text), as ``bench study`` writes them."""
        return dict(_call(self._inner.outputs))

    def write(self, directory: PathLike) -> None:
        """Writes the study's files into ``directory``, all or nothing."""
        _call(self._inner.write, os.fspath(directory))

    def __repr__(self) -> str:
        return (
            f"StudyResult({self.data['scenario']!r}, robots={self.data['robots']}, "
            f"recommended_poses={self.recommended_poses})"
        )


def study(
    scenario: PathLike,
    robots: int = _calbench.study_default_robots(),
    target_mm: Optional[float] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    *,
    plan_cache: bool = True,
    progress: Union[bool, None, ProgressCallback] = True,
) -> StudyResult:
    """Studies a scenario before measuring (``bench study``, the same
    defaults): identifiability of every code at the nominal model and at
    ``robots`` simulated robots, the pose and noise sweeps, plan
    sensitivity, the spread diagnosis and the recommended pose count (the
    smallest whose mean error is within ``target_mm``, default 1.1 × the
    sweep's best). Written into ``out`` when given (all or nothing).

    ``progress`` as in :func:`run`, called after each stage
    (:data:`STUDY_STAGES`) and each simulated robot. Runs on a worker thread
    without the GIL; Ctrl-C stops it between stages or robots, raising
    ``KeyboardInterrupt`` with nothing written."""
    r = StudyResult(_watch(
        progress, _calbench.study, os.fspath(scenario), int(robots),
        None if target_mm is None else float(target_mm), threads, bool(plan_cache),
    ))
    if out is not None:
        r.write(out)
    return r


class CheckResult:
    """The outcome of ``check`` (``bench check``): ``regressions`` (cells
    moved beyond their allowance), ``outcome`` (the dict ``bench check
    --json`` prints) and ``markdown`` (its table)."""

    def __init__(self, outcome: dict, markdown: str) -> None:
        self.outcome = outcome
        self.markdown = markdown
        self.regressions = int(outcome["regressions"])

    def __repr__(self) -> str:
        return f"CheckResult(regressions={self.regressions})"


_TOL_MM, _TOL_REL, _ALPHA = _calbench.check_defaults()


def check(
    run: PathLike,
    baseline: PathLike,
    tol_mm: float = _TOL_MM,
    tol_rel: float = _TOL_REL,
    alpha: float = _ALPHA,
    allow_other_scenario: bool = False,
    exact: bool = False,
) -> CheckResult:
    """Compares the run at ``run`` (its directory or ``summary.json``) with
    ``baseline`` (``bench check``; the same defaults): a baseline run
    directory whose robots pair with the run's (the same truth and plan
    hashes) is compared robot by robot (paired t tests); a bare
    ``summary.json``, or ``exact=True``, compares the summaries: the same
    sample must agree to 1e-9, another sample is tested cell by cell
    (Welch tests). Holm-adjusted at family-wise ``alpha``, practical
    tolerances ``tol_mm`` mm (two samples) and ``tol_rel``. Nothing is
    written."""
    outcome, md = _call(
        _calbench.check, os.fspath(run), os.fspath(baseline),
        float(tol_mm), float(tol_rel), float(alpha), bool(allow_other_scenario),
        bool(exact),
    )
    return CheckResult(json.loads(outcome), md)

