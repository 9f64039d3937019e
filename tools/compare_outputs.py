#!/usr/bin/env python3
"""Compare the outputs of two `bench` binaries, file by file.

    python3 tools/compare_outputs.py OLD_BENCH NEW_BENCH [--work DIR] [--quick]

Runs the same commands with both binaries — `run` on both bundled scenarios
(and a campaign), `run --shard` + `merge`, `check`, `study`, `simulate`,
`describe`, `calibrate` on the three datasets of `../shared/data` and
`verify` — each into its own directory, and compares every file written and
the standard output. What legitimately differs between two runs of the same
code is masked before comparing, and only that: wall and CPU times
(`wall_s`, `*_ms`, `timing`), the commit and build fields of
`metadata.json`, and the times printed on stdout ("… in 4.7 s", "(1.93
ms)"). Everything else must be byte-identical. Exit 0 when every output
agrees, 1 otherwise (the differing files are listed with their first
differing line).

Used to show that a refactoring leaves the outputs unchanged (issue "one
library with a front door").
"""

import argparse
import difflib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT.parent / "shared" / "data"

# Keys whose values are times or build identity (masked).
TIME_KEYS = re.compile(r"(^wall_s$|_ms$|^timing$|^cpu_s$|^elapsed|^git_commit$|^commit$|^built$|^rustc$|^host$|^started$|^finished$|^date$)")
# Times in text outputs: "4.7 s", "(1.93 ms)", "in 0.8 s".
TEXT_TIMES = re.compile(r"\b\d+(\.\d+)? ?(s|ms)\b")


def mask_json(v):
    if isinstance(v, dict):
        return {k: ("<masked>" if TIME_KEYS.search(k) else mask_json(x)) for k, x in v.items()}
    if isinstance(v, list):
        return [mask_json(x) for x in v]
    return v


def normalised(path: Path, base: Path) -> list:
    # The case directories differ only in their root (old/ or new/).
    text = path.read_text(errors="replace").replace(str(base), "<work>")
    if path.suffix == ".json":
        try:
            return json.dumps(mask_json(json.loads(text)), indent=1, sort_keys=True).splitlines()
        except json.JSONDecodeError:
            pass
    if path.suffix in (".md", ".txt", ".out", ".err", ".yaml"):
        text = TEXT_TIMES.sub("<t>", text)
    return text.splitlines()


def commands(quick: bool):
    """(name, argv, expected exit status) of every case; `{out}` is the case's
    directory, `{root}` the repository."""
    k = DATA / "kr150_synthetic"
    a = DATA / "abb_irb120_laser_tracker"
    t = DATA / "tiago_mocap"
    robots = ["--robots", "4"] if quick else []
    cases = [
        ("run_six_axis", ["run", "scenarios/six_axis.toml", "--out", "{out}/r", "--quiet"] + robots, 0),
        ("run_scara", ["run", "scenarios/scara.toml", "--out", "{out}/r", "--quiet"] + robots, 0),
        ("run_campaign", ["run", "scenarios/campaigns/noise_scara.toml", "--robots", "2", "--out", "{out}/r", "--quiet"], 0),
        ("shard0", ["run", "scenarios/scara.toml", "--robots", "4", "--shard", "0/2", "--out", "{out}/s0", "--quiet"], 0),
        ("shard1", ["run", "scenarios/scara.toml", "--robots", "4", "--shard", "1/2", "--out", "{out}/s1", "--quiet"], 0),
        ("merge", ["merge", "{work}/shard0/s0", "{work}/shard1/s1", "--out", "{out}/m"], 0),
        ("cshard0", ["run", "scenarios/campaigns/noise_scara.toml", "--robots", "2", "--plans", "2", "--shard", "0/2", "--out", "{out}/s", "--quiet"], 0),
        ("cshard1", ["run", "scenarios/campaigns/noise_scara.toml", "--robots", "2", "--plans", "2", "--shard", "1/2", "--out", "{out}/s", "--quiet"], 0),
        ("merge_campaign", ["merge", "{work}/cshard1/s", "{work}/cshard0/s", "--out", "{out}/m"], 0),
        ("check_same", ["check", "{work}/merge/m", "--baseline", "{work}/merge/m"], 0),
        ("check_json", ["check", "{work}/merge/m", "--baseline", "{root}/results/scara", "--json"], None),
        ("study", ["study", "scenarios/scara.toml", "--robots", "2", "--out", "{out}/st"], 0),
        ("simulate", ["simulate", "scenarios/six_axis.toml", "--poses", "40", "--verify-poses", "10", "--out", "{out}/sim.csv"], 0),
        ("describe", ["describe", "--robot", str(t / "tiago_48_schunk.urdf"), "--tip", "wrist_ft_tool_link", "--out", "{out}/t.toml"], 0),
        ("calibrate_sim", ["calibrate", "--robot", "{root}/scenarios/robots/six_axis.toml", "--data", "{work}/simulate/sim.csv", "--out", "{out}/c"], 0),
        ("calibrate_kr150", ["calibrate", "--robot", str(k / "kr150_like.urdf"), "--data", str(k / "six_axis_200.csv"), "--out", "{out}/c"], 0),
        ("calibrate_abb", ["calibrate", "--robot", str(a / "irb120.urdf"), "--data", "{work}/irb120.csv", "--length-unit", "mm", "--angle-unit", "deg", "--out", "{out}/c"], 0),
        ("calibrate_abb_toml", ["calibrate", "--robot", "{root}/scenarios/robots/abb_irb120.toml", "--data", "{work}/irb120.csv", "--length-unit", "mm", "--angle-unit", "deg", "--groups", "00101", "--out", "{out}/c"], 0),
        ("calibrate_tiago", ["calibrate", "--robot", str(t / "tiago_48_schunk.urdf"), "--tip", "wrist_ft_tool_link", "--data", str(t / "qualisys_2021-11-30_static_postures.csv"), "--verify", str(t / "qualisys_2021-11-26_static_postures.csv"), "--out", "{out}/c"], 0),
        ("sessions_tiago", ["calibrate", "--robot", str(t / "tiago_48_schunk.urdf"), "--tip", "wrist_ft_tool_link", "--data", str(t / "qualisys_2021-11-30_static_postures.csv"), "--data", str(t / "qualisys_2021-11-26_static_postures.csv"), "--out", "{out}/c"], 0),
        ("verify_tiago", ["verify", "--calibrated", "{work}/calibrate_tiago/c", "--data", str(t / "qualisys_2021-11-26_static_postures.csv"), "--out", "{out}/v"], 0),
        ("calibrate_abb_points", ["calibrate", "--robot", str(a / "irb120.urdf"), "--data", "{work}/irb120.csv", "--length-unit", "mm", "--angle-unit", "deg", "--points", "1,3", "--groups", "kinematic", "--out", "{out}/c"], 0),
        ("sessions_split", ["calibrate", "--robot", str(k / "kr150_like.urdf"), "--data", str(k / "six_axis_200.csv"), "--split-at", "100", "--per-session", "offsets", "--out", "{out}/c"], 0),
        ("verify_points", ["verify", "--calibrated", "{work}/calibrate_abb/c", "--data", "{work}/irb120.csv", "--length-unit", "mm", "--angle-unit", "deg", "--points", "1,2,3", "--nominal", str(a / "irb120.urdf"), "--out", "{out}/v"], 0),
        ("error_sessions_auto", ["calibrate", "--robot", str(k / "kr150_like.urdf"), "--data", str(k / "six_axis_200.csv"), "--data", str(k / "six_axis_200.csv"), "--groups", "auto", "--out", "{out}/c"], 1),
        ("error_sessions_same", ["calibrate", "--robot", str(k / "kr150_like.urdf"), "--data", str(k / "six_axis_200.csv"), "--data", str(k / "six_axis_200.csv"), "--out", "{out}/c"], 1),
        ("error_shared_points", ["calibrate", "--robot", str(k / "kr150_like.urdf"), "--data", str(k / "six_axis_200.csv"), "--shared-points", "--out", "{out}/c"], 1),
        ("error_points", ["calibrate", "--robot", str(a / "irb120.urdf"), "--data", "{work}/irb120.csv", "--length-unit", "mm", "--angle-unit", "deg", "--points", "4", "--out", "{out}/c"], 1),
        ("error_verify_own_dir", ["verify", "--calibrated", "{work}/calibrate_abb/c", "--data", "{work}/irb120.csv", "--length-unit", "mm", "--angle-unit", "deg", "--out", "{work}/calibrate_abb/c"], 1),
        ("calibrate_refused", ["calibrate", "--robot", "{work}/wrong_six_axis.toml", "--data", "{work}/simulate/sim.csv", "--out", "{out}/c"], 1),
        ("error_unknown_key", ["calibrate", "--robot", "{root}/scenarios/robots/six_axis.toml", "--data", "{root}/README.md", "--out", "{out}/c"], 1),
    ]
    return cases


def irb120_csv(work: Path):
    d = DATA / "abb_irb120_laser_tracker"
    cols = [
        (d / f).read_text().split("\n")
        for f in ("commanded_joints.txt", "measured_SMR_1.txt", "measured_SMR_2.txt", "measured_SMR_3.txt")
    ]
    lines = ["q1,q2,q3,q4,q5,q6,x1,y1,z1,x2,y2,z2,x3,y3,z3,split"]
    for i, row in enumerate(zip(*cols)):
        if not row[0].strip():
            continue
        vals = " ".join(row).split()
        lines.append(",".join(vals) + ("," + ("ident" if i < 200 else "verif")))
    (work / "irb120.csv").write_text("\n".join(lines) + "\n")


def run_all(bench: str, work: Path, quick: bool):
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    irb120_csv(work)
    # A description with a joint 0.15 m off: a refused
    # calibration (its failed report).
    six = (ROOT / "scenarios/robots/six_axis.toml").read_text()
    (work / "wrong_six_axis.toml").write_text(six.replace("point = [1.55, 0.0, 1.866]", "point = [1.70, 0.0, 1.866]", 1))
    env = dict(os.environ, CALBENCH_PLAN_CACHE="off")
    for name, argv, status in commands(quick):
        out = work / name
        out.mkdir()
        args = [a.format(out=out, work=work, root=ROOT) for a in argv]
        p = subprocess.run([bench] + args, cwd=ROOT, env=env, capture_output=True, text=True)
        (out / "stdout.out").write_text(p.stdout)
        (out / "stderr.err").write_text(p.stderr)
        (out / "status.txt").write_text(f"{p.returncode}\n")
        if status is not None and p.returncode != status:
            print(f"{bench}: {name}: exit {p.returncode}, expected {status}:\n{p.stderr}", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--work", default="/tmp/calbench_compare")
    ap.add_argument("--quick", action="store_true", help="4 robots per scenario run")
    ap.add_argument("--compare-only", action="store_true", help="compare the outputs already in --work")
    ap.add_argument("--reuse-old", action="store_true", help="keep the old binary's outputs already in --work")
    a = ap.parse_args()
    work = Path(a.work)
    for tag, b in (("old", a.old), ("new", a.new)):
        if not a.compare_only and not (tag == "old" and a.reuse_old and (work / "old").is_dir()):
            run_all(str(Path(b).resolve()), work / tag, a.quick)
    old, new = work / "old", work / "new"
    files_old = {p.relative_to(old) for p in old.rglob("*") if p.is_file()}
    files_new = {p.relative_to(new) for p in new.rglob("*") if p.is_file()}
    bad = 0
    for f in sorted(files_old ^ files_new):
        print(f"only in {'old' if f in files_old else 'new'}: {f}")
        bad += 1
    for f in sorted(files_old & files_new):
        x, y = normalised(old / f, old), normalised(new / f, new)
        if x != y:
            bad += 1
            d = list(difflib.unified_diff(x, y, lineterm="", n=0))
            print(f"differs: {f} ({len(d)} diff lines), first: {d[2:4] if len(d) > 3 else d}")
    n = len(files_old & files_new)
    print(f"{n} files compared, {bad} differ")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
