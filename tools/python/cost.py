#!/usr/bin/env python3
"""Cost of calbench.calibrate from Python against `bench calibrate` on kr150
(code 00001, the default groups by evidence would add the candidates' fits):
the median over fresh calls of the Python call's wall time and of its
report's timings, and the CLI's report timings (same data, same options).

    python tools/python/cost.py [--calls 21]   # in the venv with the wheel
"""
import argparse, json, os, statistics, subprocess, tempfile, time
from pathlib import Path

import calbench

ROOT = Path(__file__).resolve().parents[2]
K = ROOT.parent / "shared" / "data" / "kr150_synthetic"
BENCH = Path(os.environ.get("CALBENCH_BIN", ROOT / "target" / "release" / "bench"))


def total(t):
    return sum(t[k] for k in ("identify_ms", "statistics_ms", "selection_ms", "outliers_ms"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=21)
    a = ap.parse_args()
    robot = calbench.Robot.from_urdf(K / "kr150_like.urdf")
    q, p, v = calbench.load_measurements(robot, K / "six_axis_200.csv")
    py_wall, py_ident, py_total, cli_ident, cli_total = [], [], [], [], []
    for _ in range(a.calls):
        t0 = time.perf_counter()
        cal = calbench.calibrate(robot, q, p, split=v, groups="00001")
        py_wall.append((time.perf_counter() - t0) * 1e3)
        py_ident.append(cal.report["timing"]["identify_ms"])
        py_total.append(total(cal.report["timing"]))
        with tempfile.TemporaryDirectory() as d:
            subprocess.run([str(BENCH), "calibrate", "--robot", str(K / "kr150_like.urdf"), "--data",
                            str(K / "six_axis_200.csv"), "--groups", "00001", "--out", d],
                           check=True, capture_output=True)
            t = json.loads((Path(d) / "report.json").read_text())["timing"]
            cli_ident.append(t["identify_ms"])
            cli_total.append(total(t))
    m = statistics.median
    print(f"kr150, code 00001, {a.calls} fresh calls each (medians, ms):")
    print(f"  identify_ms: Python {m(py_ident):.2f}, CLI {m(cli_ident):.2f} (ratio {m(py_ident) / m(cli_ident):.3f})")
    print(f"  all stages:  Python {m(py_total):.2f}, CLI {m(cli_total):.2f}")
    print(f"  Python call wall time (arrays in, report dict out): {m(py_wall):.2f}")


if __name__ == "__main__":
    main()
