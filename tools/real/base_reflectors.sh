#!/usr/bin/env bash
# The IRB 120's drift, measured (issue "Your robot on the bench", the auto
# code's gap): the tool reflectors re-expressed, pose by pose, in the frame of
# the three reflectors fixed on the robot's base (the rigid fit of each pose's
# base triad onto its median over poses 0-199; a pose with a bad base reading
# uses the mean shift of its good ones), then calibrated on 0-199 and verified
# on 200-999 as in predicted_vs_real.sh, then `bench init --truth-from` that
# calibration and `bench run`. Prints the comparison and the mean residual per
# block of poses. Needs numpy. Run from the repository root after
# `cargo build --release`.
set -euo pipefail
cd "$(dirname "$0")/../.."
B=$PWD/target/release/bench
S=$PWD/../shared/data/abb_irb120_laser_tracker
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export CALBENCH_PLAN_CACHE=off
python3 - "$S" "$tmp/irb_base.csv" <<'PY'
import sys
import numpy as np
d, out = sys.argv[1], sys.argv[2]
j = np.loadtxt(f"{d}/commanded_joints.txt")
tool = [np.loadtxt(f"{d}/measured_SMR_{k}.txt") for k in (1, 2, 3)]
base = np.stack([np.loadtxt(f"{d}/measured_base_{k}.txt") for k in (1, 2, 3)], 1)
good = np.abs(base - np.median(base, axis=0)).max(axis=2) < 1.0  # zeros, 60-130 mm off
ref = np.median(base[:200], axis=0)
def rigid(p, q):  # R, t with R p + t ~ q (Kabsch)
    pc, qc = p.mean(0), q.mean(0)
    u, _, vt = np.linalg.svd((p - pc).T @ (q - qc))
    r = vt.T @ np.diag([1, 1, np.sign(np.linalg.det(vt.T @ u.T))]) @ u.T
    return r, qc - r @ pc
with open(out, "w") as o:
    o.write("q1,q2,q3,q4,q5,q6,x1,y1,z1,x2,y2,z2,x3,y3,z3,split\n")
    for i in range(len(j)):
        g = good[i]
        if g.all():
            r, t = rigid(base[i], ref)
        else:
            r, t = np.eye(3), (ref[g] - base[i][g]).mean(0)
        pts = [r @ s[i] + t for s in tool]
        o.write(",".join([f"{v:.6f}" for v in j[i]] + [f"{v:.6f}" for p in pts for v in p]
                         + ["ident" if i < 200 else "verif"]) + "\n")
PY
IRB=scenarios/robots/abb_irb120.toml
for g in 00001 00101 auto; do
    "$B" calibrate --robot "$IRB" --data "$tmp/irb_base.csv" --length-unit mm --angle-unit deg \
        --groups "$g" --out "$tmp/cal_$g" >/dev/null 2>&1
done
"$B" init --robot "$IRB" --truth-from "$tmp/cal_auto" --instrument tracker --out "$tmp/pred" >/dev/null 2>&1
"$B" run "$tmp/pred/scenario.toml" --out "$tmp/pred/run" --quiet >/dev/null 2>&1
python3 - "$tmp" <<'PY'
import csv, json, sys
import numpy as np
tmp = sys.argv[1]
robots = list(csv.DictReader(open(f"{tmp}/pred/run/robots.csv")))
pred = {}
for row in json.load(open(f"{tmp}/pred/run/summary.json"))["rows"]:
    c = row["code"]
    means = sorted(float(x[f"mean_mm_{c}"]) for x in robots if x.get(f"mean_mm_{c}"))
    q = lambda p: means[min(len(means) - 1, max(0, round(p * (len(means) - 1))))]
    pred[c] = {"mean_mm": row["mean_mm"], "robot_mean_p05_mm": q(0.05), "robot_mean_p95_mm": q(0.95)}
print("| code | real mean, base frame (mm) | predicted (5-95 % of robots) | real vs predicted |")
print("|---|---|---|---|")
for g in ("00001", "00101", "auto"):
    r = json.load(open(f"{tmp}/cal_{g}/report.json"))
    p = pred[r["code"]]
    real = r["verification"]["after"]["mean_mm"]
    print(f"| `{r['code']}` | {real:.3f} | {p['mean_mm']:.3f} ({p['robot_mean_p05_mm']:.3f}-{p['robot_mean_p95_mm']:.3f}) "
          f"| {100 * (real / p['mean_mm'] - 1):+.0f} % |")
rows = list(csv.DictReader(open(f"{tmp}/cal_auto/residuals.csv")))
pose = np.array([int(x["line"]) - 2 for x in rows])
e = np.array([[float(x[k]) for k in ("ex_mm", "ey_mm", "ez_mm")] for x in rows])
print("\n| poses | mean residual (x, y, z), mm |\n|---|---|")
for s in list(range(0, 400, 50)) + list(range(400, 1000, 200)):
    w = 50 if s < 400 else 200
    m = (pose >= s) & (pose < s + w)
    x, y, z = e[m].mean(0)
    print(f"| {s}-{s + w - 1} | ({x:+.3f}, {y:+.3f}, {z:+.3f}) |")
PY
