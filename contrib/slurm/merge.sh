#!/bin/bash
# The merge step of a sharded rehabtune study (submitted by submit.sh after the array):
#
#   sbatch --dependency=afterok:<array job> merge.sh OUT N
#
# Joins OUT/shard-1-of-N … OUT/shard-N-of-N into OUT/merged (tables, best.toml, sensitivity of
# the merged best, figures). A shard that is missing or did not finish makes it fail (exit 1,
# naming the shard): resubmit that task (`sbatch --array=K array.sh STUDY OUT N`), then this step.
#SBATCH --job-name=rehabtune-merge
set -euo pipefail
out=${1:?usage: sbatch merge.sh OUT N}
n=${2:?usage: sbatch merge.sh OUT N}
shards=()
for k in $(seq 1 "$n"); do
  # A missing folder is left out: merge then names the missing shard.
  if [ -d "$out/shard-$k-of-$n" ]; then
    shards+=("$out/shard-$k-of-$n")
  fi
done
if [ ${#shards[@]} -eq 0 ]; then
  echo "no shard folder $out/shard-*-of-$n" >&2
  exit 1
fi
exec "${REHABTUNE:-rehabtune}" merge "${shards[@]}" --out "$out/merged" \
  --threads "${SLURM_CPUS_PER_TASK:-1}"
