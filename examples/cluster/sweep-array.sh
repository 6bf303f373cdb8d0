#!/bin/bash
# A sweep as a Slurm job array: array task K of N runs shard K/N of the sweep into one
# folder shared by all tasks (docs/cluster.md). Submit with as many tasks as shards,
# numbered from 0, then the merge once they have all ended:
#
#   job=$(sbatch --parsable --array=0-7 examples/cluster/sweep-array.sh SWEEP.toml OUT)
#   sbatch --dependency=afterany:$job examples/cluster/sweep-merge.sh OUT
#
# A task that is killed or times out leaves its finished points; submitting the array
# again runs only what is missing. STRATA names the binary if it is not on the PATH.
#SBATCH --job-name=strata-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=strata-sweep-%A_%a.out
set -euo pipefail
sweep=${1:?usage: sbatch --array=0-(N-1) sweep-array.sh SWEEP.toml OUT}
out=${2:?usage: sbatch --array=0-(N-1) sweep-array.sh SWEEP.toml OUT}
exec "${STRATA:-strata}" sweep "$sweep" --out "$out" \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --threads "${SLURM_CPUS_PER_TASK:-1}"
