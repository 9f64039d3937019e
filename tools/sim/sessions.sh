#!/usr/bin/env bash
# Several sessions on bench-simulated robots: robots 0–3 of
# scenarios/six_axis.toml, each measured in 3 sessions (the instrument set up
# anew, other poses and noise: `bench simulate --session`), 40 identification
# and 100 verification poses per session; every session calibrated alone and
# all three pooled (`bench calibrate --data ×3`), verification RMS per session.
# Writes results/sim/sessions.md. Run from the repository root after
# `cargo build --release`.
set -euo pipefail
B=${BENCH:-target/release/bench}
R=scenarios/robots/six_axis.toml
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
rms() { python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(f\"{r['verification']['after']['rms_mm']:.4f}\")" "$1"; }
out=results/sim/sessions.md
{
echo "# Several sessions on bench-simulated robots"
echo
echo "\`tools/sim/sessions.sh\`: robots 0–3 of \`scenarios/six_axis.toml\`, 3 sessions each"
echo "(the instrument set up anew, other poses and noise), 40 identification and 100"
echo "verification poses per session. Verification RMS (mm) of each session, calibrated on"
echo "its own poses (\`--approach off\`, as the pooled fit has no approach selection) and on"
echo "the three sessions pooled (each its own measuring frame and points)."
echo
echo "| robot | code | session | alone | pooled |"
echo "|---|---|---|---|---|"
for r in 0 1 2 3; do
  for s in 1 2 3; do
    "$B" simulate scenarios/six_axis.toml --robot-index $r --session $s --poses 40 --verify-poses 100 --out "$T/r${r}s$s.csv" >/dev/null 2>&1
  done
  for g in 00001 00101; do
    "$B" calibrate --robot $R --groups $g --approach off --data "$T/r${r}s1.csv" --data "$T/r${r}s2.csv" --data "$T/r${r}s3.csv" --out "$T/p" >/dev/null 2>&1
    for s in 1 2 3; do
      "$B" calibrate --robot $R --groups $g --approach off --data "$T/r${r}s$s.csv" --out "$T/a" >/dev/null 2>&1
      a=$(rms "$T/a/report.json")
      p=$(python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(f\"{r['sessions'][int(sys.argv[2])-1]['verification']['rms_mm']:.4f}\")" "$T/p/report.json" $s)
      echo "| $r | \`$g\` | $s | $a | $p |"
    done
  done
done
} > "$out.tmp"
python3 - "$out.tmp" <<'PY' >> "$out.tmp"
import sys, statistics as st
rows=[l.split('|') for l in open(sys.argv[1]) if l.startswith('| ') and l[2].isdigit()]
print()
for g in ('00001','00101'):
    a=[float(r[4]) for r in rows if g in r[2]]; p=[float(r[5]) for r in rows if g in r[2]]
    better=sum(1 for x,y in zip(a,p) if y<x)
    print(f"`{g}`: mean over the {len(a)} sessions alone {st.mean(a):.4f} mm, pooled {st.mean(p):.4f} mm; pooled better in {better} of {len(a)}.")
    print()
PY
mv "$out.tmp" "$out"
cat "$out"
