#!/usr/bin/env bash
# Submits a caustic render as N shards on Slurm, and its merge:
#
#   scripts/slurm/submit.sh SCENE N [OUT] [-- RENDER_ARGS...]
#
# an array job of N tasks (shard.sbatch: `caustic render --shard I/N
# --checkpoint .. --resume`, requeueable) and a merge job (merge.sbatch)
# that starts when every task succeeded (--dependency=afterok on each
# task). OUT [default: out/SCENE.png] gets the merged PNG and EXR; the
# parts, the checkpoints and the logs go to OUT's folder, in
# SCENE.parts/ (with `jobs`, the job ids for requeue.sh). Prints
# "ARRAY_JOB_ID MERGE_JOB_ID".
#
# Slurm requeues a task itself when its node fails or it is preempted;
# a task that failed otherwise (killed, out of time) is requeued with
# requeue.sh, which also re-arms the merge's dependency.
#
# Environment: CAUSTIC (the binary [default: target/release/caustic of
# this checkout]), CPUS_PER_TASK [default: 1], SBATCH_ARGS (more sbatch
# options for both jobs, e.g. --partition=render --time=2:00:00).
# Every node must see SCENE, the binary and OUT's folder at the same
# paths (a shared file system), as render farms do.
set -euo pipefail
usage="usage: submit.sh SCENE N [OUT] [-- RENDER_ARGS...]"
scene=${1:?$usage}
n=${2:?$usage}
shift 2
out=
if [ $# -gt 0 ] && [ "$1" != -- ]; then out=$1; shift; fi
if [ $# -gt 0 ]; then [ "$1" = -- ] || { echo "$usage" >&2; exit 2; }; shift; fi
[[ $n =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: N must be a whole number above 0, not '$n'" >&2; exit 2; }
[ -f "$scene" ] || { echo "submit.sh: no scene file $scene" >&2; exit 1; }

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
caustic=${CAUSTIC:-$repo/target/release/caustic}
[ -x "$caustic" ] || { echo "submit.sh: no caustic binary at $caustic (cargo build --release, or set CAUSTIC)" >&2; exit 1; }
caustic=$(cd "$(dirname "$caustic")" && pwd)/$(basename "$caustic")
scene=$(cd "$(dirname "$scene")" && pwd)/$(basename "$scene")
name=$(basename "${scene%.*}")
out=${out:-out/$name.png}
mkdir -p "$(dirname "$out")"
out=$(cd "$(dirname "$out")" && pwd)/$(basename "$out")
parts=$(dirname "$out")/$name.parts
mkdir -p "$parts"

export CAUSTIC=$caustic SCENE=$scene PARTS=$parts OUT=$out N=$n RENDER_ARGS="$*"
# shellcheck disable=SC2086 # SBATCH_ARGS is a list of words
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array="0-$((n - 1))" --cpus-per-task="${CPUS_PER_TASK:-1}" \
    --output="$parts/shard-%a.log" --export=ALL "$here/shard.sbatch")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="$("$here/requeue.sh" --dependency "$array" "$n")" \
    --output="$parts/merge.log" --export=ALL "$here/merge.sbatch")
merge=${merge%%;*}
echo "$array $merge $n" > "$parts/jobs"
echo "$array $merge"
