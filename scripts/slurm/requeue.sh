#!/usr/bin/env bash
# Requeues shards of a render submitted by submit.sh that failed (killed,
# out of time, a bad node), and re-arms the merge job's dependency, which
# Slurm marks as never satisfied once a task it waits for has failed:
#
#   scripts/slurm/requeue.sh PARTS_DIR TASK...
#
# PARTS_DIR is the render's SCENE.parts folder (its `jobs` file names the
# jobs). A requeued task resumes from its checkpoint, so it loses at most
# one pass, and the merged image is the same bit for bit.
#
# (`requeue.sh --dependency ARRAY N` prints the merge's dependency:
# afterok on each of the N tasks. On the whole array it would stay
# failed after a requeue; per task it is re-armed.)
set -euo pipefail
if [ "${1:-}" = --dependency ]; then
    array=${2:?} n=${3:?}
    dep="afterok"
    for ((i = 0; i < n; i++)); do dep+=":${array}_$i"; done
    echo "$dep"
    exit 0
fi
parts=${1:?usage: requeue.sh PARTS_DIR TASK...}
shift
[ $# -gt 0 ] || { echo "usage: requeue.sh PARTS_DIR TASK..." >&2; exit 2; }
read -r array merge n < "$parts/jobs" || { echo "requeue.sh: no $parts/jobs (made by submit.sh)" >&2; exit 1; }
for t in "$@"; do
    scontrol requeue "${array}_$t"
    # Slurm holds a requeued job for two minutes before it may start again.
    scontrol update jobid="${array}_$t" StartTime=now
done
scontrol update jobid="$merge" dependency="$("$0" --dependency "$array" "$n")"
echo "requeued shards $* of job $array; merge job $merge waits for them again"
