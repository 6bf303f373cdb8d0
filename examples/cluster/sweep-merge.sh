#!/bin/bash
# Gathers the shards of a sweep into OUT/sweep.csv and its plots, once the array tasks of
# sweep-array.sh have ended (docs/cluster.md). It fails, naming the points, if some shard
# did not finish; resubmit the array (it resumes) and merge again.
#
#   sbatch --dependency=afterany:$job examples/cluster/sweep-merge.sh OUT
#SBATCH --job-name=strata-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=strata-merge-%j.out
set -euo pipefail
out=${1:?usage: sbatch sweep-merge.sh OUT}
exec "${STRATA:-strata}" sweep merge "$out"
