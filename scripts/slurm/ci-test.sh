#!/usr/bin/env bash
# The Slurm test of .ci/run: a one-node cluster on localhost renders the
# default scene as 4 shards (an array job) and merges them (a job that
# depends on the array). Two shards are killed mid-render and requeued:
# shard 1 by `scancel --signal=KILL` (Slurm ends the job: SIGTERM, then
# SIGKILL after KillWait, as a preemption does) and shard 2's process by a
# plain SIGKILL (as a crash does: nothing written but its checkpoint).
# The merged image must equal a one-process render bit for bit, and both
# shards must have resumed from their checkpoints.
# Run as root on a machine with slurm-wlm and munge (.ci/run installs
# them); CAUSTIC is the binary [default: target/release/caustic].
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
export CAUSTIC=${CAUSTIC:-$repo/target/release/caustic}
work=$(mktemp -d /tmp/caustic-slurm.XXXXXX)
scene=$repo/datasets/cornell-box/cornell-box.xml
args=(--size 160x120 --spp 512 --seed 7)
start=$(date +%s)

fail() {
    echo "slurm test: FAILED: $*" >&2
    squeue >&2 || true
    for f in "$work"/out/*.parts/*.log; do [ -f "$f" ] && { echo "== $f" >&2; tail -n 20 "$f" >&2; }; done
    tail -n 20 "$work/cluster/slurmctld.log" >&2 || true
    "$here/local-cluster.sh" stop "$work/cluster" || true
    exit 1
}

"$here/local-cluster.sh" start "$work/cluster"
export SLURM_CONF=$work/cluster/slurm.conf
trap '"$here/local-cluster.sh" stop "$work/cluster" || true' EXIT

state() { scontrol -o show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }
wait_for() { # JOB STATES... : waits up to 5 minutes for the job to be in one of STATES
    local job=$1 s
    shift
    for _ in $(seq 1500); do
        s=$(state "$job")
        for want in "$@"; do [ "$s" = "$want" ] && return 0; done
        scontrol -o show job "$job" 2>/dev/null | grep -q 'Reason=DependencyNeverSatisfied' \
            && fail "job $job will never start: its dependency failed"
        sleep 0.2
    done
    fail "job $job is $s, waited for $*"
}

read -r array merge < <(CPUS_PER_TASK=1 "$here/submit.sh" "$scene" 4 "$work/out/cornell-box.png" -- "${args[@]}")
echo "submitted: shards $array, merge $merge"
parts=$work/out/cornell-box.parts

checkpoint() { # I: waits for shard I's first checkpoint
    for _ in $(seq 3000); do [ -f "$parts/checkpoint-$1-of-4.exr" ] && return 0; sleep 0.05; done
    fail "shard $1 wrote no checkpoint"
}
wait_for "${array}_1" RUNNING
checkpoint 1
scancel --signal=KILL "${array}_1"
wait_for "${array}_1" FAILED CANCELLED COMPLETED
[ "$(state "${array}_1")" = COMPLETED ] && fail "shard 1 finished before it was killed"
echo "shard 1 killed by scancel ($(state "${array}_1")); requeueing it"
"$here/requeue.sh" "$parts" 1
wait_for "${array}_2" RUNNING
checkpoint 2
pkill -KILL -f -- "--shard 2/4" || fail "no process of shard 2 to kill"
wait_for "${array}_2" FAILED CANCELLED COMPLETED
[ "$(state "${array}_2")" = COMPLETED ] && fail "shard 2 finished before it was killed"
[ -f "$parts/shard-2-of-4.exr" ] && fail "shard 2 wrote its output though killed"
echo "shard 2's process killed ($(state "${array}_2")); requeueing it"
"$here/requeue.sh" "$parts" 2

wait_for "$merge" COMPLETED FAILED CANCELLED TIMEOUT
[ "$(state "$merge")" = COMPLETED ] || fail "the merge job ended $(state "$merge")"
for i in 1 2; do
    grep -q "restart 1" "$parts/shard-$i.log" || fail "shard $i did not run again"
    grep "resuming" "$parts/shard-$i.log" || fail "shard $i did not resume from its checkpoint"
done
cat "$parts/merge.log"
slurm_secs=$(( $(date +%s) - start ))

# The same render in one process, and the two compared bit for bit.
"$CAUSTIC" render "$scene" "${args[@]}" --out "$work/single.png"
"$CAUSTIC" compare --exact "$work/out/cornell-box.exr" "$work/single.exr" || fail "the merged image differs from the single render"
echo "slurm test: passed (the cluster, 4 shards with two killed and requeued, and the merge took ${slurm_secs} s; $(( $(date +%s) - start )) s in all)"
# The daemons' pid files are in $work: stop them before it goes.
"$here/local-cluster.sh" stop "$work/cluster"
trap - EXIT
rm -rf "$work"
