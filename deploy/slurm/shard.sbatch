#!/usr/bin/env bash
# One shard of a calbench run: a task of a Slurm array. `bench run` reads
# SLURM_ARRAY_TASK_ID / _MIN / _COUNT and runs the robots r with
# r mod COUNT = ID − MIN, writing their raw rows and a manifest into
# $CALBENCH_OUT/shard-<task id>. Submit with submit.sh (it also queues the merge).
#SBATCH --job-name=calbench-shard
#SBATCH --cpus-per-task=1
#SBATCH --output=calbench-shard-%A_%a.out
set -euo pipefail
: "${CALBENCH_SCENARIO:?set CALBENCH_SCENARIO to the scenario file}"
: "${CALBENCH_OUT:?set CALBENCH_OUT to the run directory}"
bench="${CALBENCH_BENCH:-bench}"
# shellcheck disable=SC2086  # CALBENCH_ARGS is a list of options
exec "$bench" run "$CALBENCH_SCENARIO" ${CALBENCH_ARGS:-} --quiet \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$CALBENCH_OUT/shard-$SLURM_ARRAY_TASK_ID"
