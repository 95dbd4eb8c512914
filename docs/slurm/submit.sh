#!/bin/bash
# Submits a mountsim design study to Slurm: the shard array, then the merge and the finish,
# which start once every array task has succeeded. Run it in the study's directory (shards/,
# logs/ and the results go there). MOUNTSIM_SHARDS (64), MOUNTSIM_SAMPLES (100000),
# MOUNTSIM_SPEC (scenes/design-standard.json) and MOUNTSIM (mountsim) choose the study; the
# jobs see them. Further arguments go to both sbatch calls (e.g. --partition=long).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export MOUNTSIM_SHARDS=${MOUNTSIM_SHARDS:-64}
mkdir -p shards logs
array=$(sbatch --parsable --array="1-${MOUNTSIM_SHARDS}" "$@" "$here/design-array.sbatch")
finish=$(sbatch --parsable --dependency="afterok:${array%%;*}" "$@" "$here/merge-finish.sbatch")
echo "array job ${array%%;*}, finish job ${finish%%;*}"
