#!/usr/bin/env bash
# The merge of a sharded caustic render: run by submit.sh after every task
# of the shard array succeeded (--dependency=afterok). `caustic merge`
# checks that the N parts belong together and are complete, and writes
# OUT (.png and .exr) equal bit for bit to a one-machine render.
#SBATCH --job-name=caustic-merge
#SBATCH --open-mode=append
set -euo pipefail
parts=()
for ((i = 0; i < N; i++)); do parts+=("$PARTS/shard-$i-of-$N.exr"); done
exec "$CAUSTIC" merge "${parts[@]}" --out "$OUT"
