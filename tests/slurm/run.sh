#!/usr/bin/env bash
# A real single-node Slurm cluster for the shard/merge test: munged,
# slurmctld and slurmd started here from a generated configuration in a
# temporary directory, a 4-task array of the SCARA scenario (8 robots) and
# its dependent merge job submitted with deploy/slurm/submit.sh, and the
# merged summary.json rows, table.csv and robots.csv compared byte for byte
# with a single-process run. Everything started is stopped on exit.
#
#   tests/slurm/run.sh [path/to/bench]     (default: target/release/bench)
#
# Needs root (the daemons) and Debian's slurm-wlm and munge (installed with
# apt-get when missing). Skipped, saying why, when not root or without
# apt-get — except under CI=true, where that is a failure.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
bench=$(realpath "${1:-target/release/bench}")

skip() {
    if [ "${CI:-}" = "true" ]; then
        echo "slurm test: FAILED: $1 (CI=true: the cluster test must run)" >&2
        exit 1
    fi
    echo "slurm test: SKIPPED: $1" >&2
    exit 0
}

[ "$(id -u)" = 0 ] || skip "needs root to run munged, slurmctld and slurmd"
[ -x "$bench" ] || { echo "slurm test: no bench binary at $bench (cargo build --release)" >&2; exit 1; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    command -v apt-get >/dev/null || skip "slurm-wlm and munge are not installed and there is no apt-get"
    echo "slurm test: installing slurm-wlm and munge" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null \
        || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null; }
fi

work=$(mktemp -d /tmp/calbench-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
    set +e
    if [ -n "${SLURM_CONF:-}" ]; then
        scancel --quiet --user=root 2>/dev/null
    fi
    for f in slurmd.pid slurmctld.pid munged.pid; do
        if [ -s "$work/$f" ]; then
            pid=$(cat "$work/$f")
            kill "$pid" 2>/dev/null
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            kill -9 "$pid" 2>/dev/null
        fi
    done
    rm -rf "$work"
}
trap cleanup EXIT

# munge with its own key and socket, so a system munged is left alone.
dd if=/dev/urandom of="$work/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge.key"
munged --force --key-file="$work/munge.key" --socket="$work/munge.socket" \
    --pid-file="$work/munged.pid" --log-file="$work/munged.log" \
    --seed-file="$work/munge.seed"

cpus=$(nproc)
mem=$(awk '/MemTotal/ { print int($2 / 1024 / 2) }' /proc/meminfo)
mkdir -p "$work/spool" "$work/state"
cat >"$work/slurm.conf" <<EOF
ClusterName=calbench
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge.socket
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"

echo "slurm test: waiting for the node" >&2
for i in $(seq 120); do
    state=$(sinfo --noheader --format=%T 2>/dev/null | head -1 || true)
    [ "$state" = idle ] && break
    if [ "$i" = 120 ]; then
        echo "slurm test: the node did not come up (state '$state')" >&2
        tail -20 "$work/slurmctld.log" "$work/slurmd.log" >&2
        exit 1
    fi
    sleep 1
done

# Waits until the queue is empty; the state of job $1.
wait_for() {
    for i in $(seq 600); do
        [ -z "$(squeue --noheader 2>/dev/null)" ] && break
        if [ "$i" = 600 ]; then
            echo "slurm test: jobs still queued after 600 s" >&2
            squeue >&2
            exit 1
        fi
        sleep 1
    done
    scontrol show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' || true
}

run="$work/run"
ids=$(BENCH="$bench" deploy/slurm/submit.sh scenarios/scara.toml 4 "$run" --robots 8)
echo "slurm test: submitted $ids" >&2
merge_id=${ids##* }
state=$(wait_for "$merge_id")
if [ ! -f "$run/merged/summary.json" ]; then
    echo "slurm test: no merged outputs (merge job $merge_id: ${state:-gone})" >&2
    cat "$run"/*.out >&2 || true
    exit 1
fi
for t in 0 1 2 3; do
    grep -q '"source": "slurm"' "$run/shard-$t/manifest.json" \
        || { echo "slurm test: shard $t did not take its index from Slurm" >&2; exit 1; }
done

"$bench" run scenarios/scara.toml --robots 8 --quiet --out "$work/single" >/dev/null
rows() { grep -v -e '"wall_s"' -e '"threads"' "$1/summary.json"; }
status=0
for f in table.csv robots.csv; do
    if cmp -s "$run/merged/$f" "$work/single/$f"; then
        echo "slurm test: $f identical" >&2
    else
        echo "slurm test: FAILED: merged $f differs from the single-process run" >&2
        status=1
    fi
done
if diff <(rows "$run/merged") <(rows "$work/single") >/dev/null; then
    echo "slurm test: summary.json rows identical" >&2
else
    echo "slurm test: FAILED: merged summary.json differs from the single-process run" >&2
    status=1
fi

# A campaign of 2 cells as 2 array shards: the merge rebuilds every cell and
# the campaign table, byte for byte those of the single-process campaign.
campaign=$(realpath tests/slurm/campaign.toml)
crun="$work/campaign"
ids=$(BENCH="$bench" deploy/slurm/submit.sh "$campaign" 2 "$crun" --robots 4)
echo "slurm test: submitted the campaign, $ids" >&2
cstate=$(wait_for "${ids##* }")
if [ ! -f "$crun/merged/campaign.csv" ]; then
    echo "slurm test: FAILED: no merged campaign (merge job: ${cstate:-gone})" >&2
    cat "$crun"/*.out >&2 || true
    exit 1
fi
mkdir -p "$work/csingle"
"$bench" run "$campaign" --robots 4 --quiet --out "$work/csingle/merged" >/dev/null
cells=0
for f in campaign.csv campaign.svg campaign.md; do
    if ! cmp -s "$crun/merged/$f" "$work/csingle/merged/$f"; then
        echo "slurm test: FAILED: merged campaign $f differs from the single-process campaign" >&2
        status=1
    fi
done
for d in "$work/csingle/merged"/c*/; do
    c=$(basename "$d")
    cells=$((cells + 1))
    for f in table.csv robots.csv scenario.toml; do
        if ! cmp -s "$crun/merged/$c/$f" "$d/$f"; then
            echo "slurm test: FAILED: campaign cell $c: merged $f differs" >&2
            status=1
        fi
    done
    if ! diff <(rows "$crun/merged/$c") <(rows "$d") >/dev/null; then
        echo "slurm test: FAILED: campaign cell $c: merged summary.json differs" >&2
        status=1
    fi
done
[ "$cells" = 2 ] || { echo "slurm test: FAILED: $cells campaign cells, expected 2" >&2; status=1; }
[ "$status" = 0 ] && echo "slurm test: campaign of $cells cells × 2 shards identical to the single-process campaign" >&2

[ "$status" = 0 ] && echo "slurm test: passed (4 array tasks + dependent merge, ${state:-merge done}; a campaign of 2 cells × 2 shards)" >&2
exit "$status"
