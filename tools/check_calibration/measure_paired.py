#!/usr/bin/env python3
"""The paired `bench check` measured: false alarms of a harmless change and
detection of regressions injected inside the pipeline, each against a
baseline of the same seeds (issue "Regression checks that pair robots").

    python3 tools/check_calibration/measure_paired.py [--runs 20]

For each of `--runs` seed pairs (robot seed 30000 + j, planning seed
40000 + j) on both bundled scenarios, the baseline is `bench run` of the
program as built (`target/release/bench`), and every case is a run of the
same seeds by a build of HEAD with `inject_pipeline.patch` applied
(`target/inject-pipeline`; the injections are off unless their environment
variable is set), checked with the defaults against the baseline's run
directory: `bench check RUN --baseline BASELINE_DIR --json` (robots paired
by their truth and plan hashes). A run counts as flagged when `bench check`
exits 1.

- harmless: Gauss-Newton's sum of squares summed backwards
  (`CALBENCH_INJECT_HARMLESS`); the robots that changed a discrete decision
  (a code's rank, or its prediction errors by more than 1e-6 relative: a
  line search or a significance test that went the other way) are counted
  from both runs' raw rows (`bench run --shard 0/1`, then `bench merge`);
- identified parameters moved by f times each robot's own standard errors,
  a sign drawn per robot and parameter (`CALBENCH_INJECT_SE_FRACTION`);
- the compensation's inverse model aimed at a point biased by b mm
  (`CALBENCH_INJECT_COMP_BIAS_MM`);
- the theodolites' angle noise × 2 (`CALBENCH_INJECTED_NOISE_FACTOR`).

f and b are per scenario, sized on seed pair 0 to worsen the compensated
mean by about 10 %, 5 % and 2 % (the worsening measured in every run is in
the table). Writes `paired.md` and `paired_runs.csv` here.

`--robots N [--plans K] --scenarios six_axis,scara --cases "NAME;..."` runs
only those, with the scenario's robot (and plan) count set, into
`paired_<N>[_plans_<K>].md` and its `_runs.csv` (how the detection grows with
the baseline's size). Needs
`cargo build --release` first; the injected build takes a few minutes
(`CALBENCH_INJECTED_BIN=PATH` uses one built already).
"""
import argparse, csv, json, os, statistics, subprocess, sys, tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import measure  # noqa: E402  (the scenario copy and the patched build)
from measure import copy  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parents[2] / "results" / "check_calibration"  # where it writes
TOOLS = Path(__file__).resolve().parent  # the patches
BENCH = Path(os.environ.get("CALBENCH_BIN", ROOT / "target" / "release" / "bench"))
SCENARIOS = ["six_axis", "scara"]
# (name, environment per scenario); the regression sizes were found on seed
# pair 0 (two trial runs each; the worsening grows about as f² and, on the
# SCARA, as 97 b + 579 b² %/mm).
SE = {"six_axis": {"10": "0.638", "5": "0.454", "2": "0.294"}, "scara": {"10": "0.836", "5": "0.605", "2": "0.397"}}
BIAS = {"six_axis": {"10": "0.208", "5": "0.145", "2": "0.092"}, "scara": {"10": "0.072", "5": "0.041", "2": "0.0185"}}
CASES = [("harmless: a reassociated sum", lambda sc: {"CALBENCH_INJECT_HARMLESS": "1"})]
CASES += [(f"parameters + f·SE, ≈ {p} %", lambda sc, p=p: {"CALBENCH_INJECT_SE_FRACTION": SE[sc][p]}) for p in ("10", "5", "2")]
CASES += [(f"compensation bias b, ≈ {p} %", lambda sc, p=p: {"CALBENCH_INJECT_COMP_BIAS_MM": BIAS[sc][p]}) for p in ("10", "5", "2")]
CASES += [("measurement noise × 2", lambda sc: {"CALBENCH_INJECTED_NOISE_FACTOR": "2"})]


def injected_binary():
    """The bench binary of HEAD with inject_pipeline.patch applied."""
    return measure.injected_binary("inject_pipeline.patch", "inject-pipeline")


def run(binary, path, out, env, raw=False):
    """`bench run` into `out` (through a shard and `bench merge` when the raw
    rows are wanted: `out/raw/robots.jsonl`)."""
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True, env=env)
    if raw:
        subprocess.run([str(binary), "run", str(path), "--shard", "0/1", "--out", str(out / "raw"), "--quiet"], **quiet)
        subprocess.run([str(binary), "merge", str(out / "raw"), "--out", str(out)], **quiet)
    else:
        subprocess.run([str(binary), "run", str(path), "--out", str(out), "--quiet"], **quiet)


def discrete_changes(a, b):
    """Robots whose rank or prediction errors (> 1e-6 relative) of any code
    differ between two raw runs."""
    rows = lambda d: {r["index"]: r for r in map(json.loads, open(d / "raw" / "robots.jsonl"))}
    ra, rb = rows(a), rows(b)
    n = 0
    for i, x in ra.items():
        y = rb.get(i)
        if y is None:
            continue
        for cx, cy in zip(x["rows"], y["rows"]):
            mx = statistics.fmean(cx["norms_mm"]) if cx["norms_mm"] else 0.0
            my = statistics.fmean(cy["norms_mm"]) if cy["norms_mm"] else 0.0
            if cx["rank"] != cy["rank"] or abs(mx - my) > 1e-6 * max(abs(mx), 1e-12):
                n += 1
                break
    return n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--robots", type=int, default=None)
    ap.add_argument("--plans", type=int, default=None)
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--cases", default=None, help="case names separated by semicolons (default: all)")
    a = ap.parse_args()
    scenarios = a.scenarios.split(",")
    cases = [c for c in CASES if a.cases is None or c[0] in a.cases.split(";")]
    if a.cases is not None and len(cases) != len(a.cases.split(";")):
        sys.exit(f"--cases: one of {a.cases!r} is not a case; cases: {', '.join(c for c, _ in CASES)}")
    inj = Path(os.environ["CALBENCH_INJECTED_BIN"]) if "CALBENCH_INJECTED_BIN" in os.environ else injected_binary()
    env0 = {k: v for k, v in os.environ.items() if not k.startswith("CALBENCH_INJECT")}
    env0.setdefault("CALBENCH_PLAN_CACHE", str(Path(tempfile.gettempdir()) / "calbench-paired-cache"))
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for sc in scenarios:
            for j in range(a.runs):
                path = copy(sc, tmp, 30000 + j, 40000 + j, a.robots, a.plans)
                base = tmp / f"{sc}_{j}_base"
                run(BENCH, path, base, env0, raw=True)
                bsum = json.load(open(base / "summary.json"))
                bcomp = bsum["compensation"]["after_mean_mm"]
                for name, extra in cases:
                    d = tmp / f"{sc}_{j}_{len(out)}"
                    harmless = name.startswith("harmless")
                    run(inj, path, d, dict(env0, **extra(sc)), raw=harmless)
                    r = subprocess.run([str(BENCH), "check", str(d), "--baseline", str(base), "--json"],
                                       env=env0, capture_output=True, text=True)
                    if r.returncode not in (0, 1):
                        sys.exit(f"bench check failed: {r.stderr}")
                    o = json.loads(r.stdout)
                    moved = [f"{c['row']}/{c['cell']}" for c in o["cells"] if c["regression"]]
                    comp = next(c for c in o["cells"] if c["row"] == "compensation")
                    mean_cells = [c for c in o["cells"] if c["cell"] in ("mean_mm", "after_mean_mm")
                                  and c.get("detectable") is not None and c["baseline"]]
                    rsum = json.load(open(d / "summary.json"))
                    out.append(dict(
                        scenario=sc, case=name, run=j, exit=r.returncode, regressions=o["regressions"],
                        cells=len(o["cells"]), comparison=o["comparison"],
                        paired=(o.get("pairing") or {}).get("paired", 0),
                        compensated_change_pct=100 * (rsum["compensation"]["after_mean_mm"] / bcomp - 1),
                        compensated_detectable_pct=100 * comp["detectable"] / comp["baseline"] if comp.get("detectable") is not None else "",
                        min_detectable_pct=min(100 * c["detectable"] / abs(c["baseline"]) for c in mean_cells) if mean_cells else "",
                        discrete_changes=discrete_changes(base, d) if harmless else "",
                        moved=" ".join(moved)))
                print(f"{sc}: seed pair {j} done", file=sys.stderr)
    stem = "paired" + (f"_{a.robots}" if a.robots else "") + (f"_plans_{a.plans}" if a.plans else "")
    with open(HERE / f"{stem}_runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(out[0].keys()))
        w.writeheader()
        w.writerows(out)
    import shlex
    write_table(a.runs, out, scenarios, cases, stem, shlex.join(sys.argv[1:]))


def write_table(runs, out, scenarios, cases, stem, args):
    md = ["# `bench check` robot by robot: false alarms and detection, measured\n",
          f"`python3 tools/check_calibration/measure_paired.py {args}`: for {runs} seed pairs per scenario "
          "(robot seed 30000 + j, planning seed 40000 + j) a baseline run of the program, then each case — a build "
          "with `inject_pipeline.patch`, the change switched on by its environment variable — on the same seeds, "
          "checked with the defaults against the baseline's run directory (`bench check RUN --baseline DIR`: the "
          "robots paired by their hashes, mean paired differences, Holm over all cells at α = 1 %, practical "
          "tolerance 1 % of the baseline). Flagged: `bench check` exits 1. Worsening: the compensated mean of the "
          "run against the baseline's, the median over the seed pairs (range). Detectable: the paired shift of the "
          "compensated mean found with 95 % power, `(t_{1−α/2m,ν} + t_{0.95,ν}) · SE` of its mean paired difference, "
          "as % of the baseline (median over the seed pairs): it depends on how differently the change moves the "
          "robots.\n",
          "| case | " + " | ".join(f"{sc}: flagged | worsening | detectable" for sc in scenarios) + " |",
          "|---" * (1 + 3 * len(scenarios)) + "|"]
    for name, _ in cases:
        cells = []
        for sc in scenarios:
            rr = [r for r in out if r["scenario"] == sc and r["case"] == name]
            k = sum(int(r["exit"]) == 1 for r in rr)
            ch = sorted(float(r["compensated_change_pct"]) for r in rr)
            det = [float(r["compensated_detectable_pct"]) for r in rr if r["compensated_detectable_pct"] != ""]
            cells += [f"{k} / {len(rr)} ({100 * k / len(rr):.0f} %)",
                      f"{statistics.median(ch):+.2f} % ({ch[0]:+.2f} to {ch[-1]:+.2f})",
                      f"{statistics.median(det):.2f} %" if det else "—"]
        md.append(f"| {name} | " + " | ".join(cells) + " |")
    md.append("\nEnvironment of each case: " + "; ".join(
        f"{sc}: f = {', '.join(SE[sc].values())}, b = {', '.join(BIAS[sc].values())} mm" for sc in scenarios) + ".\n")
    for sc in scenarios:
        rr = [r for r in out if r["scenario"] == sc and r["case"].startswith("harmless")]
        if not rr:
            continue
        dc = [int(r["discrete_changes"]) for r in rr]
        md.append(f"- {sc}, harmless change: robots that changed a discrete decision per run "
                  f"(of 20): median {statistics.median(dc):g}, max {max(dc)}; pairs per check: "
                  f"{min(int(r['paired']) for r in rr)}–{max(int(r['paired']) for r in rr)}.")
    md.append(f"\nCells flagged (`{stem}_runs.csv` has every run):\n")
    from collections import Counter
    for name, _ in cases:
        for sc in scenarios:
            c = Counter(m for r in out if r["scenario"] == sc and r["case"] == name for m in r["moved"].split())
            if c:
                md.append(f"- {sc}, {name}: " + ", ".join(f"`{k}` {v}" for k, v in c.most_common(5)))
    (HERE / f"{stem}.md").write_text("\n".join(md) + "\n")
    print((HERE / f"{stem}.md").read_text())


if __name__ == "__main__":
    main()
