#!/usr/bin/env bash
# One shard of a caustic render, as a task of a Slurm job array: task I of
# N renders `--shard I/N`, checkpointing every pass and resuming from its
# checkpoint, so a task that is requeued (preempted, its node lost, or
# killed and `scontrol requeue`d) loses at most one pass. Submitted by
# submit.sh, which sets CAUSTIC, SCENE, PARTS and RENDER_ARGS.
#SBATCH --job-name=caustic-shard
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
i=${SLURM_ARRAY_TASK_ID:?run this as a job array task (sbatch --array)}
n=${SLURM_ARRAY_TASK_COUNT:?run this as a job array task (sbatch --array)}
echo "caustic shard $i/$n on $(hostname), restart ${SLURM_RESTART_COUNT:-0}"
# shellcheck disable=SC2086 # RENDER_ARGS is a list of words
exec "$CAUSTIC" render "$SCENE" --shard "$i/$n" \
    --out "$PARTS/shard-$i-of-$n.exr" \
    --checkpoint "$PARTS/checkpoint-$i-of-$n.exr" --resume \
    --threads "${SLURM_CPUS_PER_TASK:-1}" ${RENDER_ARGS:-}
