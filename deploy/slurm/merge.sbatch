#!/usr/bin/env bash
# The merge of a calbench run's shards (queued by submit.sh with
# --dependency=afterok on the whole array): checks the manifests and writes
# the outputs of the single-process run into $CALBENCH_OUT/merged.
#SBATCH --job-name=calbench-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=calbench-merge-%j.out
set -euo pipefail
: "${CALBENCH_OUT:?set CALBENCH_OUT to the run directory}"
bench="${CALBENCH_BENCH:-bench}"
exec "$bench" merge "$CALBENCH_OUT"/shard-* --out "$CALBENCH_OUT/merged"
