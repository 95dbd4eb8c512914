#!/bin/bash
# One Slurm array task per shard of a mountsim design study (docs/scaling.md).
# The shard count is MOUNTSIM_SHARDS (64 unless set), not Slurm's task count, so that a task
# re-run on its own (sbatch --array=17 design-array.sbatch) is still shard 17 of 64: keep it
# equal to the size of --array (submit.sh sets both).
#SBATCH --job-name=mountsim-design
#SBATCH --array=1-64
#SBATCH --cpus-per-task=8
#SBATCH --time=00:30:00
#SBATCH --output=logs/shard-%a.log
set -euo pipefail
mountsim=${MOUNTSIM:-mountsim}
spec=${MOUNTSIM_SPEC:-scenes/design-standard.json}
samples=${MOUNTSIM_SAMPLES:-100000}
shards=${MOUNTSIM_SHARDS:-64}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
mkdir -p shards
"$mountsim" design "$spec" --samples "$samples" --quiet \
    --shard "${SLURM_ARRAY_TASK_ID}/${shards}" \
    --candidates-out "shards/shard-${SLURM_ARRAY_TASK_ID}.json"
