#!/usr/bin/env python3
"""The false-alarm and detection rates of `bench check` against the committed
baselines of the bundled scenarios (`results/<scenario>/summary.json`).

    python3 tools/check_calibration/measure.py [--runs 20]

- False alarms: `--runs` runs of the unchanged program per scenario, each
  with a new robot seed (30000 + j) and a new planning seed (40000 + j),
  checked against the committed baseline; a run is a false alarm when
  `bench check` exits 1.
- Detection: the same seeds with a regression injected into the code
  (`inject.patch`, applied to a worktree of HEAD and built into
  `target/inject`): the positioning error after compensation × 1.10, 1.25,
  1.5, every calibrated code's prediction error × 1.10, and the
  instrument's angle noise × 2; detected when `bench check` exits 1.

`--cases NAME,...` runs only those cases and keeps the other cases' rows of
the existing `runs.csv` (the table is rebuilt from all rows).

Writes `README.md` (the table) and `runs.csv` here. Needs
`cargo build --release` first; the injected build takes a few minutes the
first time.
"""
import argparse, csv, os, re, subprocess, sys, tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parents[2] / "results" / "check_calibration"  # where it writes
TOOLS = Path(__file__).resolve().parent  # the patches
BENCH = Path(os.environ.get("CALBENCH_BIN", ROOT / "target" / "release" / "bench"))
SCENARIOS = ["six_axis", "scara"]
READING = "## What the table says"
# (name, environment of the injected build); None: the unchanged program.
CASES = [
    ("unchanged", None),
    ("compensation error × 1.10", {"CALBENCH_INJECTED_FACTOR": "1.10"}),
    ("compensation error × 1.25", {"CALBENCH_INJECTED_FACTOR": "1.25"}),
    ("compensation error × 1.5", {"CALBENCH_INJECTED_FACTOR": "1.5"}),
    ("prediction errors × 1.10", {"CALBENCH_INJECTED_FACTOR": "1.0", "CALBENCH_INJECTED_ROWS_FACTOR": "1.10"}),
    ("measurement noise × 2", {"CALBENCH_INJECTED_FACTOR": "1.0", "CALBENCH_INJECTED_NOISE_FACTOR": "2"}),
]


def copy(scenario, tmp, seed, planning_seed, robots=None, plans=None):
    """The bundled scenario with its robot path made absolute and the seeds
    (and, if given, the robot and plan counts) replaced, written into `tmp`."""
    text = (ROOT / "scenarios" / f"{scenario}.toml").read_text()
    text = re.sub(r'^robot = "(.*)"', lambda m: f'robot = "{ROOT / "scenarios" / m.group(1)}"', text, flags=re.M)
    text = re.sub(r"^seed = \d+", f"seed = {seed}", text, count=1, flags=re.M)
    if robots is not None:
        text = re.sub(r"^robots = \d+", f"robots = {robots}", text, count=1, flags=re.M)
    if plans is not None:
        text = re.sub(r"^plans = \d+", f"plans = {plans}", text, count=1, flags=re.M)
    head, sep, tail = text.partition("[poses]")
    tail = re.sub(r"^seed = \d+", f"seed = {planning_seed}", tail, count=1, flags=re.M)
    path = Path(tmp) / f"{scenario}_{seed}.toml"
    path.write_text(head + sep + tail)
    return path


def injected_binary(patch="inject.patch", target_dir="inject"):
    """The bench binary of HEAD with `patch` (a file here) applied, built
    into `target/<target_dir>`."""
    target = ROOT / "target" / target_dir
    with tempfile.TemporaryDirectory() as wt:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", wt, "HEAD"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            subprocess.run(["git", "-C", wt, "apply", str(TOOLS / patch)], check=True)
            subprocess.run(["cargo", "build", "--release", "--bin", "bench", "--target-dir", str(target)],
                           cwd=wt, check=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", wt],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return target / "release" / "bench"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--cases", default=None, help="comma-separated case names (default: all)")
    a = ap.parse_args()
    wanted = [c for c, _ in CASES] if a.cases is None else a.cases.split(",")
    unknown = [c for c in wanted if c not in dict(CASES)]
    if unknown:
        sys.exit(f"--cases: unknown case {unknown[0]!r}; cases: {', '.join(c for c, _ in CASES)}")
    inj = injected_binary()
    env0 = dict(os.environ)
    env0.setdefault("CALBENCH_PLAN_CACHE", str(Path(tempfile.gettempdir()) / "calbench-check-calibration-cache"))
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for sc in SCENARIOS:
            base = ROOT / "results" / sc / "summary.json"
            for j in range(a.runs):
                path = copy(sc, tmp, 30000 + j, 40000 + j)
                for name, extra in CASES:
                    if name not in wanted:
                        continue
                    env = dict(env0, **(extra or {}))
                    binary = BENCH if extra is None else inj
                    d = Path(tmp) / f"{sc}_{j}_{len(out)}"
                    subprocess.run([str(binary), "run", str(path), "--out", str(d), "--quiet"],
                                   check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                    r = subprocess.run([str(BENCH), "check", str(d), "--baseline", str(base), "--json"],
                                       env=env0, capture_output=True, text=True)
                    if r.returncode not in (0, 1):
                        sys.exit(f"bench check failed: {r.stderr}")
                    import json
                    o = json.loads(r.stdout)
                    moved = [f"{c['row']}/{c['cell']}" for c in o["cells"] if c["regression"]]
                    out.append(dict(scenario=sc, case=name, run=j, exit=r.returncode,
                                    regressions=o["regressions"], cells=len(o["cells"]),
                                    moved=" ".join(moved)))
                print(f"{sc}: run {j} done", file=sys.stderr)
    if a.cases is not None and (HERE / "runs.csv").exists():
        with open(HERE / "runs.csv", newline="") as f:
            kept = [dict(r, run=int(r["run"]), exit=int(r["exit"])) for r in csv.DictReader(f)
                    if r["case"] not in wanted]
        out = kept + out
    with open(HERE / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(out[0].keys()))
        w.writeheader()
        w.writerows(out)
    md = ["# `bench check`: false alarms and detection, measured\n",
          f"`python3 tools/check_calibration/measure.py --runs {a.runs}` (a few minutes of build, then "
          f"{a.runs} runs × {len(CASES)} cases × {len(SCENARIOS)} scenarios). Every run has a new robot seed and a new "
          "planning seed and is checked with the defaults (`bench check RUN --baseline results/<scenario>/summary.json`: "
          "Welch t tests on every cell, Holm-adjusted to a family-wise α = 1 %, and the practical tolerance 0.005 mm / 1 %). "
          "A run counts as flagged when `bench check` exits 1. The injected regressions are `inject.patch` "
          "(a build of HEAD with it applied).\n",
          "| case | " + " | ".join(f"{sc}: runs flagged" for sc in SCENARIOS) + " |",
          "|---" * (len(SCENARIOS) + 1) + "|"]
    for name, _ in CASES:
        cells = []
        for sc in SCENARIOS:
            rr = [r for r in out if r["scenario"] == sc and r["case"] == name]
            k = sum(r["exit"] == 1 for r in rr)
            cells.append(f"{k} / {len(rr)} ({100 * k / len(rr):.0f} %)")
        md.append(f"| {name} | " + " | ".join(cells) + " |")
    md.append("\nCells flagged in the flagged runs (`runs.csv` has every run):\n")
    for name, _ in CASES:
        for sc in SCENARIOS:
            from collections import Counter
            c = Counter(m for r in out if r["scenario"] == sc and r["case"] == name for m in r["moved"].split())
            if c:
                md.append(f"- {sc}, {name}: " + ", ".join(f"`{k}` {v}" for k, v in c.most_common(6)))
    # The hand-written reading of the table (from its heading on) is kept.
    old = (HERE / "README.md").read_text() if (HERE / "README.md").exists() else ""
    reading = old[old.find(READING):] if READING in old else ""
    (HERE / "README.md").write_text("\n".join(md) + "\n" + ("\n" + reading if reading else ""))
    print((HERE / "README.md").read_text())


if __name__ == "__main__":
    main()
