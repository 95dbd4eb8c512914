#!/bin/bash
# The merge of every shard of a mountsim design study and the finish (docs/scaling.md):
# submit.sh submits it to start once every array task has succeeded.
#SBATCH --job-name=mountsim-finish
#SBATCH --cpus-per-task=8
#SBATCH --time=00:30:00
#SBATCH --output=logs/finish.log
set -euo pipefail
mountsim=${MOUNTSIM:-mountsim}
spec=${MOUNTSIM_SPEC:-scenes/design-standard.json}
samples=${MOUNTSIM_SAMPLES:-100000}
shards=${MOUNTSIM_SHARDS:-64}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# Every shard by name, so that a missing one is reported as missing.
files=()
for ((i = 1; i <= shards; i++)); do
    files+=("shards/shard-${i}.json")
done
"$mountsim" merge "${files[@]}" --out shards/merged.json
"$mountsim" design "$spec" --samples "$samples" --quiet --candidates shards/merged.json \
    --out designed.json --plot designed.png --json > report.json.partial
mv report.json.partial report.json
