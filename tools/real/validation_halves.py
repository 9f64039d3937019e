#!/usr/bin/env python3
"""Splits a calibration's validation residuals (`residuals.csv`) into the
postures seen in training and the new ones, and per measured point.

A validation posture is "seen" when its joint values equal a training
posture's within 1e-3 rad / m (the TIAGo sessions revisit postures).

usage: validation_halves.py TRAIN.csv VALID.csv OUT_DIR
"""
import csv
import math
import sys

train, valid, out = sys.argv[1:4]
rows = lambda f: list(csv.DictReader(open(f)))
tr, va = rows(train), rows(valid)
joints = [h for h in tr[0] if h.endswith("_joint")]
q = lambda r: [float(r[j]) for j in joints]
tq = [q(r) for r in tr]
# residuals.csv numbers the rows by file line (header = line 1).
seen = {
    i + 2: any(max(abs(a - b) for a, b in zip(q(r), t)) < 1e-3 for t in tq)
    for i, r in enumerate(va)
}
res = [r for r in rows(f"{out}/residuals.csv") if r["set"] == "verif"]


def rms(v):
    return math.sqrt(sum(x * x for x in v) / len(v)) if v else float("nan")


def norms(pred):
    return [float(r["after_mm"]) for r in res if pred(r)]


print(f"validation postures: {sum(seen.values())} seen in training, {len(seen) - sum(seen.values())} new")
for name, pred in [
    ("all points", lambda r: True),
    ("marker 1", lambda r: r["point"] == "1"),
    ("marker 1, seen postures", lambda r: r["point"] == "1" and seen[int(r["line"])]),
    ("marker 1, new postures", lambda r: r["point"] == "1" and not seen[int(r["line"])]),
    ("all points, seen postures", lambda r: seen[int(r["line"])]),
    ("all points, new postures", lambda r: not seen[int(r["line"])]),
]:
    v = norms(pred)
    print(f"{name}: RMS {rms(v):.3f} mm over {len(v)} points")
