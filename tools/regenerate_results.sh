#!/usr/bin/env bash
# Regenerates every committed bench output in results/ from a clean tree,
# with the commands their documents give (docs/guide, results/*/README.md):
#
#     tools/regenerate_results.sh
#
# Refuses a tree whose inputs (src, scenarios, Cargo.toml, Cargo.lock) differ
# from HEAD, so no metadata.json it writes carries a "-dirty" commit. The
# hand-written analyses (results/real, results/sim, results/synthetic,
# results/check_calibration, results/plan_level, PERFORMANCE.md) hold their
# own commands and are not rewritten. tests/it/committed.rs checks the
# cheap ones against a fresh run in CI.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -n "$(git status --porcelain --untracked-files=no -- src scenarios Cargo.toml Cargo.lock)" ]; then
    echo "regenerate_results: src, scenarios or Cargo.* differ from HEAD: commit first (results must name a clean commit)" >&2
    exit 1
fi
cargo build --release --quiet
B=target/release/bench
run() { echo "+ bench $*" >&2; "$B" "$@" >/dev/null; }
# The bundled scenarios, their variants and their studies.
for s in six_axis scara scara_approach scara_no_lost_motion six_axis_kr_range; do
    run run "scenarios/$s.toml" --quiet
done
for s in six_axis scara; do
    run study "scenarios/$s.toml" --quiet
done
# 12 robots: the absorption analysis needs them to name what the
# eccentricity terms absorb (4 leave it undecided).
run study scenarios/six_axis_kr_range.toml --robots 12 --quiet
# Campaigns.
for c in instrument_vs_poses noise_scara kr_range_eccentricity; do
    run run "scenarios/campaigns/$c.toml" --quiet
done
# Selection policies at 30 poses (results/six_axis_30/README.md).
for sel in rank significance cv; do
    run run scenarios/six_axis_30.toml --select "$sel" --quiet --out "results/six_axis_30/$sel"
done
if grep -rl --include=metadata.json -e '-dirty"' results; then
    echo "regenerate_results: a metadata.json above names a dirty commit" >&2
    exit 1
fi
git status --short results
