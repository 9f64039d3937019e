"""TIAGo (real robot, motion capture) calibrated from arrays, validated on
another day's file; residuals plotted when matplotlib is installed.

    python python/examples/tiago.py [../shared/data/tiago_mocap]
"""
import sys
from pathlib import Path

import numpy as np

import calbench

d = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[3] / "shared/data/tiago_mocap")
robot = calbench.Robot.from_urdf(d / "tiago_48_schunk.urdf", tip="wrist_ft_tool_link")
q, points, _ = calbench.load_measurements(robot, d / "qualisys_2021-11-30_static_postures.csv")
vq, vpoints, _ = calbench.load_measurements(robot, d / "qualisys_2021-11-26_static_postures.csv")
cal = calbench.calibrate(robot, q, points, verify=(vq, vpoints))
print(cal, "groups chosen:", cal.report["selection"]["reason"][:80], "…")
pred = cal.robot.forward(vq)                      # (62, 4, 3) m, measuring frame
err = np.linalg.norm(pred - vpoints, axis=2) * 1e3  # mm per marker
print(f"validation RMS {np.sqrt(np.nanmean(err**2)):.3f} mm (report: {cal.report['verification']['after']['rms_mm']:.3f})")
try:
    import matplotlib.pyplot as plt
    res = cal.residuals
    v = res[res["set"] == "verif"]
    plt.plot(v["line"], v["after_mm"], ".", label="calibrated")
    plt.plot(v["line"], v["before_mm"], "x", label="nominal")
    plt.xlabel("line of the validation file"); plt.ylabel("error norm (mm)"); plt.legend()
    plt.savefig("tiago_residuals.png", dpi=120)
    print("wrote tiago_residuals.png")
except ImportError:
    pass
