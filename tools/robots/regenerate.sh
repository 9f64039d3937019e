#!/usr/bin/env bash
# Regenerates results/robots/: `bench init` on seven real robot descriptions,
# then `bench run` and `bench study` on each scenario as written (no edit).
# Run from the repository root, after `cargo build --release`:
#   tools/robots/regenerate.sh
# The IRB 120 and TIAGo descriptions are read from ../shared/data; the other
# five from tests/data/robots (their sources and licences: its README.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
B=target/release/bench
out=results/robots
D=tests/data/robots
S=../shared/data
one() {
    local name=$1
    shift
    local tmp
    tmp=$(mktemp -d)
    rm -rf "${out:?}/$name"
    "$B" init "$@" --out "$out/$name" >/dev/null 2>"$tmp/init.log"
    "$B" run "$out/$name/scenario.toml" --out "$tmp/run" --quiet >"$tmp/run.txt" 2>"$tmp/run.log"
    "$B" study "$out/$name/scenario.toml" --out "$tmp/study" --quiet >"$tmp/study.txt" 2>"$tmp/study.log"
    cp "$tmp/run/table.md" "$out/$name/table.md"
    cp "$tmp/run/summary.json" "$out/$name/summary.json"
    # The study's tables; its figures are not committed (regenerate them).
    grep -v '^!\[' "$tmp/study/study.md" >"$out/$name/study.md"
    head -1 "$tmp/run.txt" >"$out/$name/run.txt"
    rm -rf "$tmp"
    echo "$name: $(cat "$out/$name/run.txt")"
}
one abb_irb120 --robot "$S/abb_irb120_laser_tracker/irb120.urdf" --instrument tracker
one tiago --robot "$S/tiago_mocap/tiago_48_schunk.urdf" --tip wrist_ft_tool_link --instrument mocap
one ur5 --robot "$D/ur5.urdf" --tip tool0
one ur10e --robot "$D/ur10e.urdf" --tip tool0
one panda --robot "$D/panda.urdf" --tip panda_link8
one kuka_kr16_2 --robot "$D/kr16_2.urdf" --tip tool0
one so100 --robot "$D/so100.urdf" --tip gripper
