"""Tests of the calbench Python package: the same numbers as `bench
calibrate` bit for bit on the three datasets, forward kinematics that
reproduce the report, clear errors, the GIL released."""

import _thread
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import calbench

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data"
BENCH = Path(os.environ.get("CALBENCH_BIN", ROOT / "target" / "release" / "bench"))


def dataset(name):
    d = DATA / name
    if not d.is_dir():
        if os.environ.get("CI") == "true":
            pytest.fail(f"dataset {d} missing (CI=true)")
        pytest.skip(f"dataset {d} not found")
    return d


def cli(tmp_path, *args):
    """`bench calibrate ARGS --out DIR` and its report.json."""
    if not BENCH.is_file():
        pytest.fail(f"{BENCH} missing: build it with cargo build --release (or set CALBENCH_BIN)")
    out = tmp_path / "cli"
    r = subprocess.run([str(BENCH), "calibrate", *map(str, args), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return json.loads((out / "report.json").read_text()), out


def same_report(py, cli_report):
    a, b = dict(py), dict(cli_report)
    a.pop("timing", None)
    b.pop("timing", None)
    # Bit for bit: JSON numbers round-trip f64 exactly.
    assert a == b


def test_kr150_bit_for_bit_and_forward(tmp_path):
    k = dataset("kr150_synthetic")
    csv = k / "six_axis_200.csv"
    robot = calbench.Robot.from_urdf(k / "kr150_like.urdf")
    assert robot.joint_names == [f"joint{i}" for i in range(1, 7)]
    q, p, verif = calbench.load_measurements(robot, csv)
    assert q.shape == (300, 6) and p.shape == (300, 1, 3) and verif.sum() == 100
    cal = calbench.calibrate(robot, q, p, split=verif, source=str(csv))
    rep, out = cli(tmp_path, "--robot", k / "kr150_like.urdf", "--data", csv)
    same_report(cal.report, rep)
    assert cal.report["rank"] == 27
    assert abs(cal.report["verification"]["after"]["rms_mm"] - 0.0368) < 0.0368 * 0.02
    # Every output file but the report (timings) equals the CLI's.
    for name, text in cal.outputs().items():
        if name not in ("report.json", "report.md"):
            assert (out / name).read_text() == text, name
    # Arrays straight from the CSV text (SI already) give the same fit.
    raw = np.genfromtxt(csv, delimiter=",", names=True, dtype=None, encoding="utf-8")
    q2 = np.column_stack([raw[f"q{i}"] for i in range(1, 7)])
    p2 = np.column_stack([raw["x"], raw["y"], raw["z"]]).reshape(-1, 1, 3)
    cal2 = calbench.calibrate(robot, q2, p2, split=raw["split"] == "verif", source=str(csv))
    same_report(cal2.report, rep)
    # The calibrated robot's forward kinematics are the report's predictions.
    res = cal.residuals
    pred = cal.robot.forward(q)
    err = np.linalg.norm(pred[:, 0, :] - p[:, 0, :], axis=1) * 1e3
    assert np.allclose(err, res["after_mm"], atol=1e-6)
    assert len(cal.parameters) == len(rep["parameters"])


def abb_csv(d, path):
    rows = np.column_stack([np.loadtxt(d / f) for f in
                            ["commanded_joints.txt", "measured_SMR_1.txt", "measured_SMR_2.txt", "measured_SMR_3.txt"]])
    head = "q1,q2,q3,q4,q5,q6,x1,y1,z1,x2,y2,z2,x3,y3,z3,split"
    with open(path, "w") as f:
        f.write(head + "\n")
        for i, r in enumerate(rows):
            f.write(",".join(repr(float(v)) for v in r) + ("," + ("ident" if i < 200 else "verif")) + "\n")


def test_abb_bit_for_bit_from_mm_and_degrees(tmp_path):
    d = dataset("abb_irb120_laser_tracker")
    csv = tmp_path / "irb120.csv"
    abb_csv(d, csv)
    robot = calbench.Robot.from_urdf(d / "irb120.urdf")
    q, p, verif = calbench.load_measurements(robot, csv, length_unit="mm", angle_unit="deg")
    cal = calbench.calibrate(robot, q, p, split=verif, groups="00001", source=str(csv),
                             length_unit="mm", angle_unit="deg")
    rep, _ = cli(tmp_path, "--robot", d / "irb120.urdf", "--data", csv, "--length-unit", "mm",
                 "--angle-unit", "deg", "--groups", "00001")
    same_report(cal.report, rep)
    # Warnings quote the file's units and name file:line.
    worst = next(w for w in cal.warnings if w["kind"] == "worst_points")
    assert worst["points"][0]["file"] == str(csv)
    assert worst["points"][0]["in_file"]["units"] == ["deg"] * 6
    assert f"{csv}:" in worst["message"]


def test_tiago_bit_for_bit_with_verification(tmp_path):
    t = dataset("tiago_mocap")
    train = t / "qualisys_2021-11-30_static_postures.csv"
    valid = t / "qualisys_2021-11-26_static_postures.csv"
    robot = calbench.Robot.from_urdf(t / "tiago_48_schunk.urdf", tip="wrist_ft_tool_link")
    q, p, _ = calbench.load_measurements(robot, train)
    vq, vp, _ = calbench.load_measurements(robot, valid)
    cal = calbench.calibrate(robot, q, p, verify=(vq, vp), source=str(train), verify_source=str(valid))
    rep, _ = cli(tmp_path, "--robot", t / "tiago_48_schunk.urdf", "--tip", "wrist_ft_tool_link",
                 "--data", train, "--verify", valid)
    same_report(cal.report, rep)
    assert cal.report["code"] == "01111"
    # forward() applies the approach-direction terms (arm_6, arm_5, arm_2
    # here) on the moves in the rows' order, as the calibration did: the
    # calibrated robot reproduces the report's validation errors.
    assert cal.report["approach"]["chosen"]
    res = cal.residuals
    v = res[res["set"] == "verif"]
    err = np.linalg.norm(cal.robot.forward(vq) - vp, axis=2) * 1e3
    assert np.allclose(err.ravel(), v["after_mm"], atol=1e-5)
    no_dirs = np.linalg.norm(cal.robot.forward(vq, directions=np.zeros_like(vq)) - vp, axis=2) * 1e3
    assert not np.allclose(no_dirs.ravel(), v["after_mm"], atol=1e-3)


def kr150():
    k = dataset("kr150_synthetic")
    robot = calbench.Robot.from_urdf(k / "kr150_like.urdf")
    q, p, v = calbench.load_measurements(robot, k / "six_axis_200.csv")
    return robot, q, p, v


def test_arrays_are_used_converted_or_refused():
    robot, q, p, v = kr150()
    base = calbench.calibrate(robot, q, p, split=v, groups="00001").report
    # Lists, Fortran order and strided views are converted: the same fit.
    for qq in (q.tolist(), np.asfortranarray(q), np.repeat(q, 2, axis=0)[::2]):
        r = calbench.calibrate(robot, qq, p, split=v, groups="00001").report
        assert r["parameters"] == base["parameters"]
    with pytest.raises(calbench.InputError, match=r"q: dtype float32, expected float64"):
        calbench.calibrate(robot, q.astype(np.float32), p)
    with pytest.raises(calbench.InputError, match=r"q: shape \(300, 5\), expected \(n, 6\)"):
        calbench.calibrate(robot, q[:, :5], p)
    with pytest.raises(calbench.InputError, match=r"points: shape"):
        calbench.calibrate(robot, q, p[:10])
    with pytest.raises(calbench.InputError, match=r"q: empty"):
        calbench.calibrate(robot, q[:0], p[:0])
    bad = q.copy()
    bad[7, 2] = np.nan
    with pytest.raises(calbench.InputError, match=r"q: pose 7 joint 2 is not a finite number"):
        calbench.calibrate(robot, bad, p)
    half = p.copy()
    half[3, 0, 1] = np.nan
    with pytest.raises(calbench.InputError, match=r"pose 3 point 0"):
        calbench.calibrate(robot, q, half)
    with pytest.raises(ValueError, match=r"rank_tolerance must be a positive number"):
        calbench.calibrate(robot, q, p, rank_tolerance=-1.0)
    with pytest.raises(calbench.InputError, match=r"groups 'nonsense'"):
        calbench.calibrate(robot, q, p, groups="nonsense")


def test_missing_points_are_nan_and_missing_files_are_file_errors(tmp_path):
    robot, q, p, v = kr150()
    gaps = p.copy()
    gaps[5] = np.nan
    cal = calbench.calibrate(robot, q, gaps, split=v, groups="00001")
    assert cal.report["identification"]["points"] == 199
    with pytest.raises(calbench.MissingFileError) as e:
        calbench.Robot.from_urdf(tmp_path / "none.urdf")
    assert isinstance(e.value, FileNotFoundError) and "none.urdf" in str(e.value)


def test_write_is_the_cli_output_set(tmp_path):
    robot, q, p, v = kr150()
    cal = calbench.calibrate(robot, q, p, split=v)
    cal.write(tmp_path / "out")
    names = sorted(x.name for x in (tmp_path / "out").iterdir())
    assert names == sorted(cal.outputs())
    assert "calibrated.urdf" in names and "report.json" in names
    robot.write_toml(tmp_path / "r.toml")
    again = calbench.Robot.from_toml(tmp_path / "r.toml")
    assert again.joint_names == robot.joint_names
    assert np.allclose(again.forward(q[:3]), robot.forward(q[:3]), atol=1e-12)
    # The calibrated robot written as TOML and as URDF, read back, predicts
    # what it predicts (kr150's code is kinematic: all of it is geometry).
    assert cal.report["code"] == "00001"
    cal.robot.write_toml(tmp_path / "cal.toml")
    cal.robot.write_urdf(tmp_path / "cal.urdf", root="measuring")
    # By default the URDF keeps the robot's own root (the base is in
    # calibration.yaml): no measuring_frame.
    cal.robot.write_urdf(tmp_path / "own.urdf")
    own = (tmp_path / "own.urdf").read_text()
    assert "measuring_frame" not in own and "base_registration" not in own
    with pytest.raises(calbench.InputError, match="--urdf-root 'up'"):
        cal.robot.write_urdf(tmp_path / "bad.urdf", root="up")
    want = cal.robot.forward(q)
    for back in (calbench.Robot.from_toml(tmp_path / "cal.toml"),
                 calbench.Robot.from_urdf(tmp_path / "cal.urdf")):
        assert back.joint_names == robot.joint_names
        assert np.abs(back.forward(q) - want).max() < 1e-9
    four = robot.with_points(4)
    assert len(four.point_names) == 4 and four.forward(q[:2]).shape == (2, 4, 3)


def test_the_gil_is_released_while_calibrating():
    t = dataset("tiago_mocap")
    robot = calbench.Robot.from_urdf(t / "tiago_48_schunk.urdf", tip="wrist_ft_tool_link")
    q, p, _ = calbench.load_measurements(robot, t / "qualisys_2021-11-30_static_postures.csv")
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.01)

    th = threading.Thread(target=tick)
    th.start()
    t0 = time.perf_counter()
    calbench.calibrate(robot, q, p)
    t1 = time.perf_counter()
    done.set()
    th.join()
    during = [x for x in ticks if t0 < x < t1]
    # The default (seven candidate codes) takes seconds; a thread that holds
    # no GIL-free window would not tick at all.
    assert t1 - t0 > 0.2 and len(during) >= 0.5 * (t1 - t0) / 0.01 * 0.5, (t1 - t0, len(during))


def test_bad_keywords_are_named(tmp_path):
    robot = calbench.Robot.from_toml(ROOT / "scenarios" / "robots" / "six_axis_kinematic.toml")
    q = np.zeros((20, 6))
    p = np.zeros((20, 1, 3))
    for kw, exc, msg in [
        (dict(groups=1), TypeError, "groups: expected a string"),
        (dict(select=None), TypeError, "select: expected a string"),
        (dict(significance=float("nan")), ValueError, "significance: expected a finite"),
        (dict(plausible_mm=float("inf")), ValueError, "plausible_mm: expected a finite number"),
        (dict(folds=2.7), TypeError, "folds: expected a whole number"),
        (dict(split=["ident", "verif"] * 10), TypeError, "split: expected booleans"),
    ]:
        with pytest.raises(exc, match=msg):
            calbench.calibrate(robot, q, p, **kw)
    with pytest.raises(TypeError, match="robot: expected a calbench.Robot"):
        calbench.calibrate(None, q, p)
    with pytest.raises(ValueError, match="count: expected at least 1"):
        robot.with_points(-1)
    with pytest.raises(ValueError, match="count: at most"):
        robot.with_points(10**12)
    with pytest.raises(ValueError, match="robots: expected at least 1"):
        calbench.run(ROOT / "scenarios" / "scara.toml", robots=-1, out=tmp_path / "r")


def test_init_scenario_is_bench_init(tmp_path):
    urdf = ROOT / "tests" / "data" / "robots" / "ur5.urdf"
    got = calbench.init_scenario(urdf, tmp_path / "py", tip="tool0", instrument="tracker")
    assert got.files == ["scenario.toml", "robot.toml"]
    r = subprocess.run([str(BENCH), "init", "--robot", str(urdf), "--tip", "tool0",
                        "--instrument", "tracker", "--out", str(tmp_path / "cli")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for f in got.files:
        py = (tmp_path / "py" / f).read_text().replace('name = "py"', "")
        cli_text = (tmp_path / "cli" / f).read_text().replace('name = "cli"', "")
        assert py == cli_text, f
    with pytest.raises(calbench.InputError, match="--instrument 'laser'"):
        calbench.init_scenario(urdf, tmp_path / "bad", tip="tool0", instrument="laser")
    assert not (tmp_path / "bad").exists()
    with pytest.raises(ValueError, match="tool: give three numbers"):
        calbench.init_scenario(urdf, tmp_path / "bad", tip="tool0", tool=[0.1, 0.2])


def test_plan_is_bench_plan(tmp_path):
    """calbench.plan writes and returns the files bench plan writes, byte
    for byte; bad keywords raise naming them, before any work."""
    scen = ROOT / "scenarios" / "scara.toml"
    got = calbench.plan(scen, tmp_path / "py")
    assert sorted(got.files) == ["plan.md", "plan.svg", "poses.csv"]
    r = subprocess.run([str(BENCH), "plan", str(scen), "--out", str(tmp_path / "cli")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name, text in got.files.items():
        assert (tmp_path / "cli" / name).read_text() == text, name
        assert (tmp_path / "py" / name).read_text() == text, name
    codes = [c[0] for c in got.predictions]
    assert "00001" in codes and all(c[4] == 8 for c in got.predictions)
    for code, mean, ci, nx, _ in got.predictions:
        assert ci[0] <= mean <= ci[1] and nx[0] <= ci[0] and ci[1] <= nx[1], code
    assert got.travel_s <= got.travel_nearest_s
    with pytest.raises(TypeError, match="robots"):
        calbench.plan(scen, robots="8")
    with pytest.raises(ValueError, match="robots"):
        calbench.plan(scen, robots=3)
    with pytest.raises(ValueError, match="margin_m"):
        calbench.plan(scen, margin_m=-1.0)
    with pytest.raises(calbench.InputError, match="--angle-unit"):
        calbench.plan(scen, angle_unit="grad")
    assert calbench.plan(scen, poses=60).files["poses.csv"].count(",measure,") == 60


def test_simulate_is_bench_simulate_and_calibrates_as_the_cli(tmp_path):
    scen = ROOT / "scenarios" / "six_axis.toml"
    sim = calbench.simulate(scen, poses=60, verif=20, robot=1)
    assert sim.q.shape == (sim.points.shape[0], 6) and sim.seed == 1991
    assert sim.verification.sum() <= 20 and sim.robot.dof == 6
    csv = tmp_path / "sim.csv"
    r = subprocess.run([str(BENCH), "simulate", str(scen), "--poses", "60", "--verify-poses", "20",
                        "--robot-index", "1", "--out", str(csv)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    q, p, v = calbench.load_measurements(sim.robot, csv)
    assert np.array_equal(q, sim.q) and np.array_equal(v, sim.verification)
    assert np.array_equal(np.isnan(p), np.isnan(sim.points))
    assert np.array_equal(np.nan_to_num(p), np.nan_to_num(sim.points))
    cal = calbench.calibrate(sim.robot, sim.q, sim.points, split=sim.verification,
                             groups="00101", source=str(csv))
    rep, _ = cli(tmp_path, "--robot", ROOT / "scenarios" / "robots" / "six_axis.toml",
                 "--data", csv, "--groups", "00101")
    same_report(cal.report, rep)
    with pytest.raises(calbench.InputError, match="sessions count from 1"):
        calbench.simulate(scen, session=0)
    with pytest.raises(calbench.MissingFileError):
        calbench.simulate(tmp_path / "none.toml")


def test_run_writes_what_bench_run_writes_and_releases_the_gil(tmp_path):
    """`calbench.run` is `bench run`: the same table.csv and summary rows
    (wall time aside); a Python thread advances while it works."""
    if not BENCH.is_file():
        pytest.fail(f"{BENCH} missing: build it with cargo build --release (or set CALBENCH_BIN)")
    scen = ROOT / "scenarios" / "scara.toml"
    r = subprocess.run([str(BENCH), "run", str(scen), "--robots", "2", "--quiet",
                        "--out", str(tmp_path / "cli")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.01)

    t = threading.Thread(target=tick)
    t.start()
    try:
        time.sleep(0.05)
        t0 = time.monotonic()
        (res,) = calbench.run(scen, robots=2, out=tmp_path / "py")
        t1 = time.monotonic()
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if t0 < x < t1]
    # A thread sleeping 10 ms between ticks ticks ~100 times a second; with
    # the GIL held through the run it could not tick at all.
    expected = (t1 - t0) / 0.01
    assert len(during) >= max(3, 0.3 * expected), f"{len(during)} ticks in {t1 - t0:.2f} s: the GIL was held"
    assert res.scenario == "scara" and res.out == tmp_path / "py"
    assert (tmp_path / "py" / "table.csv").read_text() == (tmp_path / "cli" / "table.csv").read_text()
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert res.summary["rows"] == cli_summary["rows"]
    assert [row["code"] for row in res.table] == [row["code"] for row in cli_summary["rows"]]
    # check: the run against itself is the same sample, no regression;
    # against a doctored baseline it finds one.
    same = calbench.check(res.out, tmp_path / "cli")
    assert same.regressions == 0, same.markdown
    # A run directory as baseline pairs the robots; exact=True compares the
    # summaries within 1e-9.
    assert same.outcome["comparison"] == "paired" and same.outcome["pairing"]["paired"] == 2
    exact = calbench.check(res.out, tmp_path / "cli", exact=True)
    assert exact.regressions == 0 and exact.outcome["comparison"] == "exact"
    doctored = dict(cli_summary)
    doctored["rows"] = [dict(row, mean_mm=row["mean_mm"] * 0.5) for row in cli_summary["rows"]]
    (tmp_path / "base.json").write_text(json.dumps(doctored))
    moved = calbench.check(res.out, tmp_path / "base.json")
    assert moved.regressions > 0 and "mean_mm" in moved.markdown
    with pytest.raises(calbench.MissingFileError):
        calbench.check(tmp_path / "nowhere", tmp_path / "cli")
    with pytest.raises(calbench.InputError, match="--alpha"):
        calbench.check(res.out, tmp_path / "cli", alpha=2.0)


def test_run_reports_progress_and_stops_on_ctrl_c_with_nothing_written(tmp_path):
    """A progress callback hears every robot; Ctrl-C (a real SIGINT to the
    main thread) or an exception from the callback stops the run before the
    next robot, the exception is raised, and nothing is written: no output
    directory, no progress, no lock."""
    scen = ROOT / "scenarios" / "scara.toml"
    steps = []
    (res,) = calbench.run(scen, robots=3, out=tmp_path / "whole", threads=1,
                          progress=lambda *s: steps.append(s))
    assert sorted(steps) == [("scara", "robots", k, 3) for k in (1, 2, 3)]
    # write(dir): the same files again elsewhere.
    res.write(tmp_path / "again")
    assert (tmp_path / "again" / "table.csv").read_text() == (tmp_path / "whole" / "table.csv").read_text()
    assert res.outputs()["table.csv"] == (tmp_path / "whole" / "table.csv").read_text()

    def left(d):
        return sorted(p.name for p in d.iterdir())

    # Ctrl-C: SIGINT arrives at the main thread after the first robot.
    work = tmp_path / "int"
    work.mkdir()
    first = threading.Event()

    def interrupt():
        first.wait(60)
        _thread.interrupt_main(signal.SIGINT)

    def interrupted(**kw):
        first.clear()
        t = threading.Thread(target=interrupt)
        t.start()
        try:
            with pytest.raises(KeyboardInterrupt):
                calbench.run(scen, robots=40, threads=1, out=work / "run",
                             progress=lambda *s: first.set(), **kw)
        finally:
            first.set()
            t.join()

    # With resume the finished robots stay: one thread stopped after the
    # robot it had started, not after forty; no output was written.
    interrupted(resume=True)
    assert left(work) == ["run.partial"], left(work)
    kept = [p.name for p in (work / "run.partial").glob("robot-*.json")]
    assert 1 <= len(kept) <= 2, kept
    shutil.rmtree(work / "run.partial")
    # Without it nothing at all is left.
    interrupted()
    assert left(work) == [], left(work)
    # An exception from the callback stops the run the same way.
    class Enough(Exception):
        pass

    def fail(*s):
        raise Enough()

    with pytest.raises(Enough):
        calbench.run(scen, robots=40, threads=1, out=work / "run", progress=fail)
    assert left(work) == [], left(work)

    # Raised on the last robot's step (the work has nothing left to start):
    # the run still stops before writing.
    def fail_last(job, stage, done, total):
        if done == total:
            raise Enough()

    with pytest.raises(Enough):
        calbench.run(scen, robots=2, threads=1, out=work / "run", progress=fail_last)
    assert left(work) == [], left(work)
    with pytest.raises(calbench.InputError, match="progress"):
        calbench.run(scen, robots=1, out=work / "run", progress="yes")


def test_shards_merge_to_the_whole_run(tmp_path):
    """Two shards through `run(shard=…)` merged by `merge` are the whole
    run: the same table.csv as one process running every robot."""
    scen = ROOT / "scenarios" / "scara.toml"
    (whole,) = calbench.run(scen, robots=3, out=tmp_path / "whole", progress=False)
    assert calbench.run(scen, robots=3, out=tmp_path / "s0", shard="0/2", progress=False) == []
    assert calbench.run(scen, robots=3, out=tmp_path / "s1", shard="1/2", progress=False) == []
    merged = calbench.merge([tmp_path / "s0", tmp_path / "s1"], out=tmp_path / "merged")
    assert merged.out == tmp_path / "merged"
    assert (tmp_path / "merged" / "table.csv").read_text() == (tmp_path / "whole" / "table.csv").read_text()
    assert merged.table == whole.table
    assert calbench.merge([tmp_path / "s0", tmp_path / "s1"]).out is None
    with pytest.raises(calbench.InputError, match="--shard"):
        calbench.run(scen, robots=3, out=tmp_path / "bad", shard="2/2")
    with pytest.raises(calbench.Error):
        calbench.merge([tmp_path / "s0"])


def test_study_is_bench_study_with_progress_and_ctrl_c(tmp_path):
    """`study` computes what `bench study` writes (its study.json, wall time
    aside), reports every stage in order, and a Ctrl-C stops it between
    stages with nothing written."""
    if not BENCH.is_file():
        pytest.fail(f"{BENCH} missing: build it with cargo build --release (or set CALBENCH_BIN)")
    scen = ROOT / "scenarios" / "scara.toml"
    r = subprocess.run([str(BENCH), "study", str(scen), "--robots", "2", "--quiet",
                        "--out", str(tmp_path / "cli")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "", r.stderr
    steps = []
    s = calbench.study(scen, robots=2, out=tmp_path / "py", progress=lambda *a: steps.append(a))
    stages = [st for _, st, done, total in steps if done == total]
    assert stages == list(calbench.STUDY_STAGES), stages
    assert [a for a in steps if a[1] == "robots simulated"][-1][2:] in [(2, 2), (1, 2)]
    cli_json = json.loads((tmp_path / "cli" / "study.json").read_text())
    for d in (cli_json, s.data):
        d.pop("wall_s")
    assert s.data == cli_json
    assert s.recommended_poses == cli_json["recommended_poses"]
    py_files = sorted(p.name for p in (tmp_path / "py").iterdir())
    assert py_files == sorted(p.name for p in (tmp_path / "cli").iterdir())
    for name in py_files:
        if name.endswith(".csv"):
            assert (tmp_path / "py" / name).read_text() == (tmp_path / "cli" / name).read_text(), name

    def stop_at_sweep(job, stage, done, total):
        if stage == "identifiability at the robots":
            _thread.interrupt_main(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        calbench.study(scen, robots=2, out=tmp_path / "stopped", progress=stop_at_sweep)
    assert not (tmp_path / "stopped").exists()

    # An exception on the last stage's step (nothing left to compute): the
    # study is still not written.
    class Enough(Exception):
        pass

    def fail_last(job, stage, done, total):
        if stage == "what the groups absorb":
            raise Enough()

    with pytest.raises(Enough):
        calbench.study(scen, robots=2, out=tmp_path / "stopped", progress=fail_last)
    assert not (tmp_path / "stopped").exists()
    with pytest.raises(calbench.InputError, match="--robots"):
        calbench.study(scen, robots=0)


def pinocchio_or_skip():
    """pinocchio (PyPI `pin`), or a skip saying why: it is an optional
    comparison (the CI installs it when pip can; not having it is no
    failure, under CI=true too)."""
    try:
        import pinocchio
    except ImportError as e:
        pytest.skip(f"pinocchio not importable ({e}): `pip install pin` runs this comparison")
    return pinocchio


@pytest.mark.parametrize("name", ["kr150", "tiago"])
def test_forward_agrees_with_pinocchio_on_the_calibrated_urdf(tmp_path, name):
    """The calibrated URDF, loaded by Pinocchio (an independent URDF parser
    and forward kinematics), puts every measured point where
    `cal.robot.forward` does (1e-9 m): a purely kinematic calibration
    without approach terms is all geometry, and the URDF carries all of
    it, Hayati parallel-axis terms and the registered base included
    (`urdf_root="measuring"`; the default keeps the file's own root)."""
    pin = pinocchio_or_skip()
    if name == "kr150":
        d = dataset("kr150_synthetic")
        robot = calbench.Robot.from_urdf(d / "kr150_like.urdf")
        q, p, _ = calbench.load_measurements(robot, d / "six_axis_200.csv")
    else:
        d = dataset("tiago_mocap")
        robot = calbench.Robot.from_urdf(d / "tiago_48_schunk.urdf", tip="wrist_ft_tool_link")
        q, p, _ = calbench.load_measurements(robot, d / "qualisys_2021-11-30_static_postures.csv")
    cal = calbench.calibrate(robot, q, p, groups="00001", approach="off", urdf_root="measuring")
    moved = max(abs(x["value"] - x["nominal"]) for x in cal.parameters)
    assert moved > 1e-4, "the calibration moved nothing: the comparison would prove nothing"
    cal.write(tmp_path / "out")
    model = pin.buildModelFromUrdf(str(tmp_path / "out" / "calibrated.urdf"))
    data = model.createData()
    frames = [model.getFrameId(f"{n}_measured") for n in cal.robot.point_names]
    assert all(f < model.nframes for f in frames)
    pred = cal.robot.forward(q)
    worst = 0.0
    for i in range(q.shape[0]):
        x = pin.neutral(model)
        for j, joint in enumerate(robot.joint_names):
            jm = model.joints[model.getJointId(joint)]
            if jm.nq == 2:  # continuous: (cos, sin)
                x[jm.idx_q:jm.idx_q + 2] = (np.cos(q[i, j]), np.sin(q[i, j]))
            else:
                x[jm.idx_q] = q[i, j]
        pin.framesForwardKinematics(model, data, x)
        for k, f in enumerate(frames):
            worst = max(worst, float(np.linalg.norm(data.oMf[f].translation - pred[i, k])))
    assert worst < 1e-9, f"{name}: Pinocchio and calbench differ by {worst:.3e} m"


def test_the_readme_example_and_the_tiago_example_run(tmp_path):
    """The README's Python example runs as printed (from a directory with
    `../shared` beside it, as in a clone), and python/examples/tiago.py
    runs on the TIAGo data."""
    dataset("kr150_synthetic")
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Python: `import calbench`"):]
    code = section[section.index("```python\n") + len("```python\n"):]
    code = code[:code.index("```")]
    work = tmp_path / "clone"
    work.mkdir()
    (tmp_path / "shared").symlink_to(DATA.parent)
    r = subprocess.run([sys.executable, "-c", code], cwd=work, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (work / "out" / "report.json").is_file()
    t = dataset("tiago_mocap")
    r = subprocess.run([sys.executable, str(ROOT / "python/examples/tiago.py"), str(t)],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "validation RMS" in r.stdout, r.stdout


def test_keyword_defaults_are_the_librarys():
    """Every keyword default of calibrate, calibrate_sessions and verify is
    the library's (CalibrateSettings / VerifySettings::default), the
    defaults `bench calibrate --help` shows (a Rust test checks the flags)."""
    import inspect

    lib = json.loads(calbench._calbench.calibrate_defaults())
    lib_verify = json.loads(calbench._calbench.verify_defaults())
    checked = 0
    for f, defaults in ((calbench.calibrate, lib), (calbench.calibrate_sessions, lib), (calbench.verify, lib_verify)):
        for name, p in inspect.signature(f).parameters.items():
            if name in defaults and p.kind == p.KEYWORD_ONLY:
                assert p.default == defaults[name], (f.__name__, name, p.default, defaults[name])
                checked += 1
    assert checked >= 30, checked
    # The context rule: no groups given is the evidence's choice on one
    # session (the report says auto), kinematic on several.
    assert lib["groups"] is None


def test_sessions_and_verify_are_the_clis(tmp_path):
    """calibrate_sessions and verify give bench calibrate's (two --data)
    and bench verify's report.json, bit for bit."""
    t = dataset("tiago_mocap")
    a = t / "qualisys_2021-11-30_static_postures.csv"
    b = t / "qualisys_2021-11-26_static_postures.csv"
    urdf = t / "tiago_48_schunk.urdf"
    robot = calbench.Robot.from_urdf(urdf, tip="wrist_ft_tool_link")
    qa, pa, sa = calbench.load_measurements(robot, a)
    qb, pb, sb = calbench.load_measurements(robot, b)
    s = calbench.calibrate_sessions(robot, [(qa, pa, sa), (qb, pb, sb)], names=[str(a), str(b)])
    rep, _ = cli(tmp_path, "--robot", urdf, "--tip", "wrist_ft_tool_link", "--data", a, "--data", b)
    same_report(s.report, rep)
    assert len(s.report["sessions"]) == 2
    with pytest.raises(calbench.InputError, match="groups auto"):
        calbench.calibrate_sessions(robot, [(qa, pa), (qb, pb)], groups="auto")
    # verify: the calibration of one day on the other day's data.
    cal = calbench.calibrate(robot, qa, pa, split=sa, source=str(a))
    cal.write(tmp_path / "cal")
    v = calbench.verify(calbench.Robot.from_calibrated(tmp_path / "cal"), qb, pb, nominal=robot, source=str(b))
    out = tmp_path / "ver"
    r = subprocess.run([str(BENCH), "verify", "--calibrated", str(tmp_path / "cal"), "--data", str(b),
                        "--nominal", str(urdf), "--tip", "wrist_ft_tool_link", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    same_report(v.report, json.loads((out / "report.json").read_text()))
    assert v.report["calibrated"]["rms_mm"] < v.report["nominal"]["rms_mm"]
    assert isinstance(v.drifted, list)
    # The calibration's own robot verifies as its calibrated.toml read back
    # (which holds the values to the digits TOML writes: 1e-10 mm here).
    mine = calbench.verify(cal, qb, pb).report["calibrated"]
    assert mine["poses"] == v.report["calibrated"]["poses"]
    assert abs(mine["rms_mm"] - v.report["calibrated"]["rms_mm"]) < 1e-6
