"""The bench: simulate, init, plan, run, merge, study and check."""

from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, Tuple, Union

import numpy as np

from . import _calbench
from ._common import InputError, PathLike, _call, _count, _num, _str
from ._robot import Robot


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
    (docs/guide/your-robot.md, "From the bench to the real cell")."""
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
    absorption: Optional[bool] = None,
    progress: Union[bool, None, ProgressCallback] = True,
) -> StudyResult:
    """Studies a scenario before measuring (``bench study``, the same
    defaults): identifiability of every code at the nominal model and at
    ``robots`` simulated robots, the pose and noise sweeps, plan
    sensitivity, the spread diagnosis and the recommended pose count (the
    smallest whose mean error is within ``target_mm``, default 1.1 × the
    sweep's best). Written into ``out`` when given (all or nothing).

    ``absorption``: run the analysis of what the groups' gains absorb
    (True), skip it (False), or run it where it can decide (None: with at
    least 12 robots, as ``bench study``; ``--absorption`` asks for it).

    ``progress`` as in :func:`run`, called after each stage
    (:data:`STUDY_STAGES`) and each simulated robot. Runs on a worker thread
    without the GIL; Ctrl-C stops it between stages or robots, raising
    ``KeyboardInterrupt`` with nothing written."""
    r = StudyResult(_watch(
        progress, _calbench.study, os.fspath(scenario), int(robots),
        None if target_mm is None else float(target_mm), threads, bool(plan_cache),
        None if absorption is None else bool(absorption),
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
