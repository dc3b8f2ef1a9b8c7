#!/usr/bin/env bash
# The dataset as a Slurm job array, checked against the same grid computed on one machine.
#
# Brings up a single-node Slurm on this (Debian) machine when no controller answers: installs
# slurmctld, slurmd, slurm-client and munge when missing, starts munged, writes a minimal
# /etc/slurm/slurm.conf with this host as the only node (CPUs from nproc; no cgroups, no
# accounting, no systemd needed), starts slurmctld and slurmd. Does nothing of that when a
# controller answers already (a real cluster, or a second run).
#
# Then submits the README's job array over N shards
#   elastoss dataset --out shards/partK.csv --shard K/N --threads T --resume
# waits for it (failing on a failed task or the timeout), merges the shards, runs the same grid
# without --shard on this machine and checks that the merged file is byte-identical to it.
# Prints the wall times of the array job (submission to the last task's end) and of the
# one-machine run. Exits nonzero on any failure or mismatch.
#
# Usage: scripts/cluster/slurm-dataset.sh [--shards N] [--levels L1,L2,...] [--workdir DIR]
#            [--bin PATH] [--threads T] [--timeout SECONDS] [--setup-only]
# The working directory must be visible to every node (on this single node, any directory).
set -euo pipefail

usage() {
    sed -n '/^# Usage:/,/^# The working/p' "$0" | sed 's/^# \{0,1\}//'
}

die() {
    echo "slurm-dataset: $*" >&2
    exit 1
}

shards=4
levels=""
workdir=""
bin=""
threads=1
timeout_s=7200
setup_only=0
while [ $# -gt 0 ]; do
    case "$1" in
        --shards) shards=${2:?--shards needs a count}; shift 2 ;;
        --levels) levels=${2:?--levels needs a list}; shift 2 ;;
        --workdir) workdir=${2:?--workdir needs a directory}; shift 2 ;;
        --bin) bin=${2:?--bin needs a path}; shift 2 ;;
        --threads) threads=${2:?--threads needs a count}; shift 2 ;;
        --timeout) timeout_s=${2:?--timeout needs seconds}; shift 2 ;;
        --setup-only) setup_only=1; shift ;;
        -h|--help) usage; exit 0 ;;
        *) usage >&2; echo "slurm-dataset: unknown argument '$1'" >&2; exit 2 ;;
    esac
done
positive() { [[ "$2" =~ ^[1-9][0-9]*$ ]] || { echo "slurm-dataset: $1: '$2' is not a positive integer" >&2; exit 2; }; }
positive --shards "$shards"
positive --threads "$threads"
positive --timeout "$timeout_s"

# Seconds since the epoch, with the fraction, and a difference of two of them.
now() { date +%s.%N; }
seconds_since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

# --- Slurm on this machine ---------------------------------------------------------------------

readonly conf=/etc/slurm/slurm.conf
readonly marker="# written by elastoss scripts/cluster/slurm-dataset.sh"
host=$(hostname -s)

controller_up() { scontrol ping 2>/dev/null | grep -q 'is UP'; }
munge_up() { command -v munge >/dev/null && munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }
# The states of this host's node, e.g. "idle" or "down*"; empty when unknown.
node_state() { sinfo -h -N -n "$host" -o %t 2>/dev/null | head -n 1; }
node_ready() { [[ "$(node_state)" =~ ^(idle|mix|mixed|alloc|allocated|comp|completing)$ ]]; }

# Waits up to $2 seconds for the test $1 to succeed.
wait_for() {
    local test=$1 limit=$2 start=$SECONDS
    until $test; do
        [ $((SECONDS - start)) -lt "$limit" ] || return 1
        sleep 1
    done
}

install_packages() {
    local missing=()
    command -v slurmctld >/dev/null || missing+=(slurmctld)
    command -v slurmd >/dev/null || missing+=(slurmd)
    command -v sbatch >/dev/null || missing+=(slurm-client)
    command -v munged >/dev/null || missing+=(munge)
    [ ${#missing[@]} -eq 0 ] && return 0
    [ "$(id -u)" -eq 0 ] || die "Slurm is not installed (${missing[*]} missing) and installing it needs root"
    command -v apt-get >/dev/null || die "Slurm is not installed (${missing[*]} missing) and there is no apt-get"
    echo "installing ${missing[*]} (apt-get)" >&2
    local start log
    start=$(now)
    log=$(mktemp)
    if ! { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"; } >"$log" 2>&1; then
        tail -n 20 "$log" >&2
        die "apt-get could not install ${missing[*]} (log: $log)"
    fi
    rm -f "$log"
    echo "installed in $(seconds_since "$start") s" >&2
}

start_munge() {
    munge_up && return 0
    local key=/etc/munge/munge.key
    if [ ! -s "$key" ]; then
        mkdir -p /etc/munge
        if command -v mungekey >/dev/null; then
            mungekey --create --keyfile="$key"
        else
            dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
        fi
    fi
    # munged refuses a key or directories that others can read or write.
    chown munge:munge "$key" && chmod 0400 "$key"
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge
    chmod 0755 /run/munge
    runuser -u munge -- /usr/sbin/munged
    wait_for munge_up 15 || die "munged did not start (see /var/log/munge/munged.log)"
}

write_conf() {
    if [ -e "$conf" ] && ! grep -qF "$marker" "$conf"; then
        die "$conf exists and is not ours, but no controller answers: start that cluster, or move the file away"
    fi
    mkdir -p /etc/slurm /var/lib/slurm/slurmctld /var/lib/slurm/slurmd /var/log/slurm
    # Root runs both daemons (a throwaway single-node cluster); process tracking by the /proc
    # tree and no task plugin, so that neither cgroups nor systemd is needed; no accounting
    # (the job states are read from the controller, which keeps them for MinJobAge seconds).
    cat >"$conf.tmp" <<EOF
$marker
# A single-node cluster on this host; replace it by running the script elsewhere, or edit freely
# after removing the line above.
ClusterName=elastoss
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=3600
StateSaveLocation=/var/lib/slurm/slurmctld
SlurmdSpoolDir=/var/lib/slurm/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
    mv "$conf.tmp" "$conf"
}

ours() { grep -qF "$marker" "$conf" 2>/dev/null; }

slurmd_running() { [ -e /run/slurmd.pid ] && kill -0 "$(cat /run/slurmd.pid)" 2>/dev/null; }

bring_up_slurm() {
    if controller_up && ! ours; then
        # A cluster that is not ours: submit to it as it is (this host may be a login node).
        echo "Slurm up already: $(sinfo -h -o '%D nodes, %C CPUs (allocated/idle/other/total)')" >&2
        return 0
    fi
    if controller_up && node_ready && slurmd_running; then
        echo "Slurm up already: node $host $(sinfo -h -N -n "$host" -o '%c CPUs, %t')" >&2
        return 0
    fi
    local start
    start=$(now)
    install_packages
    [ "$(id -u)" -eq 0 ] || die "the single-node Slurm is not running, and starting it needs root"
    if ! controller_up; then
        start_munge
        write_conf
        /usr/sbin/slurmctld
        wait_for controller_up 30 || die "slurmctld did not start (see /var/log/slurm/slurmctld.log)"
    fi
    slurmd_running || /usr/sbin/slurmd
    if ! wait_for node_ready 30; then
        # A node that was down (say slurmd was killed) stays down until resumed.
        scontrol update nodename="$host" state=resume 2>/dev/null || true
        wait_for node_ready 30 \
            || die "node $host is not ready (state '$(node_state)'; see /var/log/slurm/slurmd.log)"
    fi
    echo "Slurm up: node $host $(sinfo -h -N -n "$host" -o '%c CPUs, %t') in $(seconds_since "$start") s" >&2
}

bring_up_slurm
[ "$setup_only" -eq 1 ] && exit 0

# --- The job array -----------------------------------------------------------------------------

if [ -z "$bin" ]; then
    repo=$(cd "$(dirname "$0")/../.." && pwd)
    if [ -x "$repo/target/release/elastoss" ]; then
        bin=$repo/target/release/elastoss
    else
        bin=$(command -v elastoss) || die "no elastoss binary: build it (cargo build --release) or pass --bin"
    fi
fi
[ -x "$bin" ] || die "--bin: '$bin' is not an executable"
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")

if [ -z "$workdir" ]; then
    workdir=$(mktemp -d "${TMPDIR:-/tmp}/elastoss-slurm.XXXXXX")
else
    mkdir -p "$workdir"
    # Nothing lost: a directory holding an earlier run is not reused.
    [ -z "$(ls -A "$workdir")" ] || die "--workdir: '$workdir' is not empty"
fi
workdir=$(cd "$workdir" && pwd)
mkdir -p "$workdir/shards" "$workdir/logs"

level_args=()
[ -n "$levels" ] && level_args=(--levels "$levels")

last=$((shards - 1))
minutes=$(((timeout_s + 59) / 60))
# The README's array, with this run's paths.
cat >"$workdir/dataset.sbatch" <<EOF
#!/bin/bash
#SBATCH --job-name=elastoss-dataset --array=0-$last --cpus-per-task=$threads --time=$minutes
#SBATCH --chdir=$workdir --output=$workdir/logs/part%a.out
exec "$bin" dataset --out shards/part\$SLURM_ARRAY_TASK_ID.csv --shard \$SLURM_ARRAY_TASK_ID/$shards --threads $threads --resume ${level_args[*]}
EOF

# A task asking for more CPUs than any node has would wait in the queue for ever.
most_cpus=$(sinfo -h -N -o %c | tr -dc '0-9\n' | sort -n | tail -n 1)
[ "${most_cpus:-0}" -ge "$threads" ] \
    || die "--threads $threads: no node has that many CPUs (the largest has ${most_cpus:-0})"

array_start=$(now)
job=$(sbatch --parsable "$workdir/dataset.sbatch") || die "sbatch refused the job array"
job=${job%%;*}
echo "submitted job array $job: $shards shards, $threads thread(s) each, in $workdir" >&2

in_queue() { [ -n "$(squeue -h -j "$job" -o %i 2>/dev/null)" ]; }
# Pending reasons that no amount of waiting resolves.
hopeless() {
    squeue -h -j "$job" -t PD -o %r 2>/dev/null \
        | grep -m 1 -E '^(PartitionConfig|PartitionNodeLimit|PartitionTimeLimit|BadConstraints|Invalid)'
}
waited=$SECONDS
while in_queue; do
    if reason=$(hopeless); then
        scancel "$job" || true
        die "job array $job cannot run here (pending: $reason; cancelled)"
    fi
    if [ $((SECONDS - waited)) -ge "$timeout_s" ]; then
        scancel "$job" || true
        die "job array $job still running after $timeout_s s (cancelled; logs in $workdir/logs)"
    fi
    sleep 1
done
array_s=$(seconds_since "$array_start")

# The state of every task: the controller's record (kept MinJobAge seconds after the end), else
# accounting when the cluster has it.
states=$(scontrol -o show job "$job" 2>/dev/null \
    | sed -n 's/.*ArrayTaskId=\([0-9]*\).* JobState=\([A-Z_]*\).*/'"$job"'_\1|\2/p' || true)
if [ -z "$states" ]; then
    states=$(sacct -n -X -P -j "$job" -o JobID,State 2>/dev/null || true)
fi
failed=0
for k in $(seq 0 "$last"); do
    state=$(printf '%s\n' "$states" | awk -F'|' -v id="${job}_$k" '$1 == id { print $2 }')
    if [ "$state" != COMPLETED ] || [ ! -s "$workdir/shards/part$k.csv" ]; then
        echo "slurm-dataset: task $k of job $job: state '${state:-unknown}', log $workdir/logs/part$k.out:" >&2
        tail -n 5 "$workdir/logs/part$k.out" >&2 2>/dev/null || true
        failed=1
    fi
done
[ "$failed" -eq 0 ] || die "the job array $job failed"

shard_files=()
for k in $(seq 0 "$last"); do shard_files+=("$workdir/shards/part$k.csv"); done
"$bin" merge --out "$workdir/merged.csv" "${shard_files[@]}" || die "merge failed"

# --- The same grid on one machine ------------------------------------------------------------

single_start=$(now)
"$bin" dataset --out "$workdir/single.csv" "${level_args[@]}" 2>"$workdir/logs/single.err" \
    || { tail -n 5 "$workdir/logs/single.err" >&2; die "the one-machine run failed"; }
single_s=$(seconds_since "$single_start")

rows=$(($(wc -l <"$workdir/merged.csv") - 1))
if ! cmp "$workdir/merged.csv" "$workdir/single.csv"; then
    die "MISMATCH: the merged shards ($workdir/merged.csv) differ from the one-machine run ($workdir/single.csv)"
fi
echo "identical: $rows rows, merged from $shards shards = one-machine run ($workdir)"
echo "wall time: job array ${array_s} s ($shards tasks, $threads thread(s) each, from submission to the last task's end); one machine ${single_s} s ($(nproc) threads)"
