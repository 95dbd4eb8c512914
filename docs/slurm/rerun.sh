#!/bin/bash
# Re-runs failed array tasks of a mountsim design study, then the merge and the finish once
# they have succeeded: rerun.sh TASKS [sbatch arguments], TASKS as for --array (3 or 3,17).
# Cancel the first finish job before (it waits forever on the failed task); use the same
# MOUNTSIM_* settings as for submit.sh. A task's output is the same bytes on every run.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
tasks=${1:?usage: rerun.sh TASKS [sbatch arguments], TASKS as for --array (3 or 3,17)}
shift
export MOUNTSIM_SHARDS=${MOUNTSIM_SHARDS:-64}
mkdir -p shards logs
array=$(sbatch --parsable --array="${tasks}" "$@" "$here/design-array.sbatch")
finish=$(sbatch --parsable --dependency="afterok:${array%%;*}" "$@" "$here/merge-finish.sbatch")
echo "array job ${array%%;*}, finish job ${finish%%;*}"
