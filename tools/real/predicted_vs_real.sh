#!/usr/bin/env bash
# Predicted against real (issue "Your robot on the bench", item 5): the real
# calibrations of the IRB 120 (laser tracker; identify on poses 0-199, verify
# on 200-999) and of TIAGo (motion capture; the training file, verified on the
# validation file), then `bench init --truth-from` the real calibration and
# `bench run` (20 simulated robots), and `bench init` alone (the class rule:
# what a user has before any calibration). Writes the numbers as
# results/real/predicted_vs_real.json; results/real/predicted_vs_real.md
# explains them. Run from the repository root after `cargo build --release`.
set -euo pipefail
cd "$(dirname "$0")/../.."
B=$PWD/target/release/bench
S=$PWD/../shared/data
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export CALBENCH_PLAN_CACHE=off
# IRB 120: the dataset as one CSV (degrees, mm; three reflectors).
python3 - "$S/abb_irb120_laser_tracker" "$tmp/irb.csv" <<'PY'
import sys
d, out = sys.argv[1], sys.argv[2]
rd = lambda f: [l.split() for l in open(f"{d}/{f}") if l.strip()]
j = rd("commanded_joints.txt")
s = [rd(f"measured_SMR_{k}.txt") for k in (1, 2, 3)]
with open(out, "w") as o:
    o.write("q1,q2,q3,q4,q5,q6,x1,y1,z1,x2,y2,z2,x3,y3,z3,split\n")
    for i in range(len(j)):
        o.write(",".join(j[i] + s[0][i] + s[1][i] + s[2][i] + ["ident" if i < 200 else "verif"]) + "\n")
PY
IRB=scenarios/robots/abb_irb120.toml
# The verification poses alone, for `bench verify` (the frame re-registered).
(head -1 "$tmp/irb.csv"; tail -n +202 "$tmp/irb.csv") > "$tmp/irb_verif.csv"
for g in 00001 00101 auto; do
    "$B" calibrate --robot "$IRB" --data "$tmp/irb.csv" --length-unit mm --angle-unit deg \
        --groups "$g" --out "$tmp/irb_cal_$g" >/dev/null 2>&1
    "$B" verify --calibrated "$tmp/irb_cal_$g" --data "$tmp/irb_verif.csv" --length-unit mm --angle-unit deg \
        --out "$tmp/irb_ver_$g" >/dev/null 2>&1
done
"$B" init --robot "$IRB" --truth-from "$tmp/irb_cal_auto" --instrument tracker --out "$tmp/irb_pred" 2>"$tmp/irb_pred.log" >/dev/null
"$B" run "$tmp/irb_pred/scenario.toml" --out "$tmp/irb_pred/run" --quiet >/dev/null 2>&1
"$B" init --robot "$S/abb_irb120_laser_tracker/irb120.urdf" --instrument tracker --out "$tmp/irb_before" >/dev/null 2>&1
"$B" run "$tmp/irb_before/scenario.toml" --out "$tmp/irb_before/run" --quiet >/dev/null 2>&1
# TIAGo: training and validation files; the URDF's chain to the hand.
T="$S/tiago_mocap"
TU="$T/tiago_48_schunk.urdf"
for g in 00001 00101 auto; do
    "$B" calibrate --robot "$TU" --tip wrist_ft_tool_link --data "$T/qualisys_2021-11-30_static_postures.csv" \
        --verify "$T/qualisys_2021-11-26_static_postures.csv" --groups "$g" --out "$tmp/tiago_cal_$g" >/dev/null 2>&1
done
"$B" init --robot "$TU" --tip wrist_ft_tool_link --truth-from "$tmp/tiago_cal_auto" --instrument mocap --noise 0.2 --out "$tmp/tiago_pred" 2>"$tmp/tiago_pred.log" >/dev/null
"$B" run "$tmp/tiago_pred/scenario.toml" --out "$tmp/tiago_pred/run" --quiet >/dev/null 2>&1
"$B" init --robot "$TU" --tip wrist_ft_tool_link --instrument mocap --noise 0.2 --out "$tmp/tiago_before" >/dev/null 2>&1
"$B" run "$tmp/tiago_before/scenario.toml" --out "$tmp/tiago_before/run" --quiet >/dev/null 2>&1
python3 - "$tmp" results/real/predicted_vs_real.json <<'PY'
import csv, json, math, sys
tmp, out = sys.argv[1], sys.argv[2]
def real(robot, g):
    r = json.load(open(f"{tmp}/{robot}_cal_{g}/report.json"))
    a = r["verification"]["after"]
    out = {"code": r["code"], "mean_mm": a["mean_mm"], "rms_mm": a["rms_mm"], "poses": a["poses"],
           "identification_mean_mm": r["identification"]["mean_mm"], "sigma_hat_mm": r["sigma_hat_mm"]}
    try:
        v = json.load(open(f"{tmp}/{robot}_ver_{g}/report.json"))["calibrated"]
        out["reregistered"] = {"mean_mm": v["mean_mm"], "rms_mm": v["rms_mm"]}
    except FileNotFoundError:
        pass
    # Mean residual per 100 rows (the measuring frame's drift between the sets).
    rows = list(csv.DictReader(open(f"{tmp}/{robot}_cal_{g}/residuals.csv")))
    bins = {}
    for x in rows:
        bins.setdefault((x["set"], (int(x["line"]) - 2) // 100), []).append(x)
    out["mean_residual_per_100_rows_mm"] = [
        {"set": k[0], "rows": f"{100 * k[1]}-{100 * k[1] + 99}",
         "mean_mm": sum(float(x["after_mm"]) for x in v) / len(v),
         "bias_mm": [sum(float(x[c]) for x in v) / len(v) for c in ("ex_mm", "ey_mm", "ez_mm")]}
        for k, v in sorted(bins.items(), key=lambda kv: kv[0][1])] if robot == "irb" else []
    return out
def predicted(d):
    s = json.load(open(f"{d}/run/summary.json"))
    rows = list(csv.DictReader(open(f"{d}/run/robots.csv")))
    res = {}
    for row in s["rows"]:
        c = row["code"]
        means = sorted(v for v in (float(x.get(f"mean_mm_{c}") or "nan") for x in rows) if math.isfinite(v))
        q = lambda p: means[min(len(means) - 1, max(0, round(p * (len(means) - 1))))]
        res[c] = {"mean_mm": row["mean_mm"], "rms_mm": math.hypot(row["mean_mm"], row["std_mm"]),
                  "robot_mean_p05_mm": q(0.05), "robot_mean_p95_mm": q(0.95), "robots": len(means)}
    return res
doc = {}
for robot in ["irb", "tiago"]:
    doc[robot] = {"real": {g: real(robot, g) for g in ["00001", "00101", "auto"]},
                  "predicted": predicted(f"{tmp}/{robot}_pred"),
                  "before_calibration": predicted(f"{tmp}/{robot}_before"),
                  "notes": [l.strip() for l in open(f"{tmp}/{robot}_pred.log") if l.startswith("note")]}
json.dump(doc, open(out, "w"), indent=1)
for robot, d in doc.items():
    print(robot)
    for g, r in d["real"].items():
        p = d["predicted"].get(r["code"])
        b = d["before_calibration"].get(r["code"])
        f = lambda x: "-" if x is None else f"{x['mean_mm']:.3f} ({x['robot_mean_p05_mm']:.3f}-{x['robot_mean_p95_mm']:.3f})"
        rr = r.get("reregistered")
        rr = f"; re-registered {rr['mean_mm']:.3f}" if rr else ""
        print(f"  {g} ({r['code']}): real mean {r['mean_mm']:.3f} rms {r['rms_mm']:.3f}{rr}; predicted {f(p)}; before {f(b)}")
PY
