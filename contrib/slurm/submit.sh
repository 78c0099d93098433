#!/bin/bash
# Run a rehabtune study on a Slurm cluster: N array tasks, then the merge.
#
#   contrib/slurm/submit.sh STUDY N [OUT]
#
# e.g. `contrib/slurm/submit.sh studies/bws_force.toml 16` submits array.sh as a 16-task job
# array (shard K/N per task: slices of a sampling study, restarts of a solver study, each with
# the study's whole budget) and merge.sh with --dependency=afterok on it, and prints both job
# ids. Results: OUT/shard-K-of-N per task, OUT/merged for the study (OUT defaults to
# results/studies/<study name>; it must not hold a merged result yet). Task logs:
# OUT/slurm/. Environment: CPUS (cpus per task, default 8), TIME (time limit per task, default
# 04:00:00), SBATCH_ARGS (more sbatch options, e.g. "--partition=long"), REHABTUNE (the binary,
# default: rehabtune on PATH; exported to the jobs). Before anything is created or submitted,
# each task's run is checked with `rehabtune study --dry-run` (exit 2 if one would fail).
set -euo pipefail
usage="usage: $0 STUDY N [OUT]"
study=${1:?$usage}
n=${2:?$usage}
out=${3:-results/studies/$(basename "$study" .toml)}
here=$(cd "$(dirname "$0")" && pwd)
if ! [[ $n =~ ^[1-9][0-9]*$ ]]; then
  echo "N = $n: expected a number of shards >= 1" >&2
  exit 2
fi
if [ ! -f "$study" ]; then
  echo "$study: no such study file" >&2
  exit 2
fi
if [ -e "$out/merged" ]; then
  echo "$out/merged exists: choose another OUT" >&2
  exit 2
fi
# Every task's run is checked by the binary before anything is created or submitted: the study
# file, --shard K/N, the shard's folder (what it holds; its log, for a task that resumes).
for k in $(seq 1 "$n"); do
  dir="$out/shard-$k-of-$n"
  resume=()
  if [ -f "$dir/evaluations.jsonl" ]; then
    resume=(--resume)
  fi
  if ! "${REHABTUNE:-rehabtune}" study "$study" --shard "$k/$n" --out "$dir" --dry-run \
    "${resume[@]}" >/dev/null; then
    echo "$study: shard $k/$n would fail (above); nothing submitted" >&2
    exit 2
  fi
done
mkdir -p "$out/slurm"
# shellcheck disable=SC2086 # SBATCH_ARGS is a list of options
array=$(sbatch --parsable --array="1-$n" --cpus-per-task="${CPUS:-8}" --time="${TIME:-04:00:00}" \
  --output="$out/slurm/shard-%a.out" ${SBATCH_ARGS:-} "$here/array.sh" "$study" "$out")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable --dependency="afterok:$array" --cpus-per-task="${CPUS:-8}" \
  --output="$out/slurm/merge.out" ${SBATCH_ARGS:-} "$here/merge.sh" "$out" "$n")
merge=${merge%%;*}
echo "array job $array ($n shards of $study)"
echo "merge job $merge (after the array; result in $out/merged)"
