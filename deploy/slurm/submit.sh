#!/usr/bin/env bash
# Submits a calbench run as a Slurm array of TASKS shards and a merge job
# that runs once every shard has succeeded (--dependency=afterok):
#
#   deploy/slurm/submit.sh SCENARIO TASKS OUT [bench run options…]
#   e.g. deploy/slurm/submit.sh scenarios/scara.toml 4 runs/scara --robots 8
#
# SCENARIO may be a campaign file: every shard then runs its robots of every
# cell, and the merge rebuilds every cell and campaign.md/.csv/.svg in
# OUT/merged.
# OUT must be on a file system every node sees; BENCH (default: `bench` on
# the PATH) is the calbench binary. Prints the array and merge job ids.
set -euo pipefail
if [ $# -lt 3 ]; then
    sed -n '2,14p' "$0" >&2
    exit 2
fi
scenario=$(realpath "$1")
tasks=$2
out=$(realpath -m "$3")
shift 3
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
export CALBENCH_SCENARIO="$scenario" CALBENCH_OUT="$out" CALBENCH_ARGS="$*"
# The jobs run with --chdir=OUT: a BENCH given as a path is made absolute.
bench=${BENCH:-bench}
case "$bench" in
    */*) bench=$(realpath "$bench") ;;
esac
export CALBENCH_BENCH="$bench"
array=$(sbatch --parsable --chdir="$out" --array="0-$((tasks - 1))" \
    --export=ALL "$here/shard.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --chdir="$out" --dependency="afterok:$array" \
    --kill-on-invalid-dep=yes --export=ALL "$here/merge.sbatch")
echo "array $array merge ${merge%%;*}"
