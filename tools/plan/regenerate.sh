#!/usr/bin/env bash
# bench plan on six_axis, SCARA and the IRB 120 as bench init wrote it
# (results/robots/abb_irb120): plan.md, poses.csv and plan.svg per robot, and the
# route measurement (results/plan/route.md). Run from the repository root
# after `cargo build --release --examples`.
set -euo pipefail
cd "$(dirname "$0")/../.."
B=$PWD/target/release/bench
export CALBENCH_PLAN_CACHE=off
for s in scenarios/six_axis.toml scenarios/scara.toml results/robots/abb_irb120/scenario.toml; do
    name=$(basename "$(dirname "$s")")
    [ "$name" = scenarios ] && name=$(basename "$s" .toml)
    out=results/plan/$name
    rm -rf "$out"
    "$B" plan "$s" --out "$out" | tee "$out.txt"
done
cargo run --release --quiet --example plan_route -- scenarios/six_axis.toml scenarios/scara.toml results/robots/abb_irb120/scenario.toml
