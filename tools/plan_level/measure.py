#!/usr/bin/env python3
"""How many pose plans a bench run needs for its 95 % intervals to be true.

For each bundled scenario: a reference run of many plans and robots (one
robot per plan) estimates the mean over plans and robots of every table
row; then runs of the bundled size (20 robots) with fresh robot and planning
seeds, spread over K plans, are checked for whether their `mean_ci95_mm`
contains that reference. Writes `coverage.md` and `coverage.csv` here.

    python3 tools/plan_level/measure.py [--runs 20] [--ref 200] [--plans 1,2,5,10,20]

Needs `cargo build --release` first. Seeds: reference robots 424242 and
planning 525252; run j robots 10000+j and planning 20000+j (the same for
every K, so the K-plan runs of one j share their first plans).
"""
import argparse, csv, json, os, re, subprocess, sys, tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = Path(os.environ.get("CALBENCH_BIN", ROOT / "target" / "release" / "bench"))
SCENARIOS = ["six_axis", "scara"]


def copy(scenario, tmp, seed, planning_seed, tag, extra=None):
    """The bundled scenario with other seeds (robot path made absolute)."""
    text = (ROOT / "scenarios" / f"{scenario}.toml").read_text()
    text = re.sub(r'^robot = "(.*)"', lambda m: f'robot = "{ROOT / "scenarios" / m.group(1)}"', text, flags=re.M)
    text = re.sub(r"^seed = \d+", f"seed = {seed}", text, count=1, flags=re.M)
    # The second `seed =` (in [poses]) is the planning seed.
    head, sep, tail = text.partition("[poses]")
    tail = re.sub(r"^seed = \d+", f"seed = {planning_seed}", tail, count=1, flags=re.M)
    text = head + sep + tail
    if extra:
        text = extra(text)
    path = Path(tmp) / f"{scenario}_{tag}.toml"
    path.write_text(text)
    return path


def run(path, out, robots, plans, env):
    subprocess.run([str(BENCH), "run", str(path), "--out", str(out), "--robots", str(robots),
                    "--plans", str(plans), "--quiet"], check=True, env=env,
                   stdout=subprocess.DEVNULL)
    return json.loads((Path(out) / "summary.json").read_text())


def cells(summary):
    """(row, mean, interval) of every row and the compensation."""
    out = [(r["code"], r["mean_mm"], r.get("mean_ci95_mm"), r.get("mean_se_mm")) for r in summary["rows"]]
    c = summary["compensation"]
    out.append(("compensation", c["after_mean_mm"], c.get("mean_ci95_mm"), c.get("mean_se_mm")))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--ref", type=int, default=200)
    ap.add_argument("--plans", default="1,2,5,10,20")
    ap.add_argument("--robots", type=int, default=20)
    a = ap.parse_args()
    ks = [int(k) for k in a.plans.split(",")]
    env = dict(os.environ)
    env.setdefault("CALBENCH_PLAN_CACHE", str(Path(tempfile.gettempdir()) / "calbench-plan-level-cache"))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for sc in SCENARIOS:
            ref_path = copy(sc, tmp, 424242, 525252, "ref")
            ref = run(ref_path, Path(tmp) / f"{sc}_ref", a.ref, a.ref, env)
            refs = {r: (m, se) for r, m, _, se in cells(ref)}
            print(f"{sc}: reference of {a.ref} robots on {a.ref} plans done", file=sys.stderr)
            for j in range(a.runs):
                path = copy(sc, tmp, 10000 + j, 20000 + j, f"run{j}")
                for k in ks:
                    s = run(path, Path(tmp) / f"{sc}_{j}_{k}", a.robots, k, env)
                    for r, m, ci, se in cells(s):
                        ref_m, ref_se = refs[r]
                        rows.append(dict(scenario=sc, plans=k, run=j, row=r, mean_mm=m,
                                         lo=ci[0], hi=ci[1], se_mm=se, reference_mm=ref_m,
                                         reference_se_mm=ref_se,
                                         covered=int(ci[0] <= ref_m <= ci[1])))
                print(f"{sc}: run {j} done", file=sys.stderr)
    here = ROOT / "results" / "plan_level"
    with open(here / "coverage.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    md = [f"# Coverage of the tables' 95 % intervals of the mean over re-planned runs\n",
          f"`python3 tools/plan_level/measure.py --runs {a.runs} --ref {a.ref} --plans {a.plans}`: "
          f"per scenario a reference run of {a.ref} robots on {a.ref} plans (one robot per plan) estimates "
          f"each row's mean over plans and robots; {a.runs} runs of {a.robots} robots with fresh robot and "
          f"planning seeds, on K plans, are checked for whether their `mean_ci95_mm` contains it. "
          f"Coverage counts runs × rows (every code and the compensation); "
          f"half-width is the mean of the intervals' half-widths over the reference.\n"]
    for sc in SCENARIOS:
        sub = [r for r in rows if r["scenario"] == sc]
        codes = list(dict.fromkeys(r["row"] for r in sub))
        md.append(f"\n## {sc}\n")
        md.append("| plans K | coverage (all rows) | " + " | ".join(f"`{c}`" for c in codes) + " | half-width / mean |")
        md.append("|---" * (len(codes) + 3) + "|")
        for k in ks:
            kk = [r for r in sub if r["plans"] == k]
            cov = sum(r["covered"] for r in kk) / len(kk)
            per = []
            for c in codes:
                cc = [r for r in kk if r["row"] == c]
                per.append(f"{sum(r['covered'] for r in cc)}/{len(cc)}")
            hw = sum((r["hi"] - r["lo"]) / 2 / r["reference_mm"] for r in kk) / len(kk)
            md.append(f"| {k} | {100 * cov:.1f} % | " + " | ".join(per) + f" | {100 * hw:.1f} % |")
        md.append("\nReference means (mm, their SE): " + ", ".join(
            f"`{r['row']}` {r['reference_mm']:.4f} ({r['reference_se_mm']:.4f})"
            for r in sub if r["plans"] == ks[0] and r["run"] == 0) + ".")
    (here / "coverage.md").write_text("\n".join(md) + "\n")
    print((here / "coverage.md").read_text())


if __name__ == "__main__":
    main()
