#!/bin/bash
# One shard of a rehabtune study per task of a Slurm job array (submitted by submit.sh):
#
#   sbatch --array=1-N --cpus-per-task=C array.sh STUDY OUT [N]
#
# Task K runs `rehabtune study STUDY --shard K/N` into OUT/shard-K-of-N: the K-th slice of a
# grid, random or lhs study, or restart K of a nelder-mead, pso, annealing or cmaes study.
# N is SLURM_ARRAY_TASK_COUNT unless given (give it when resubmitting single tasks, e.g.
# `sbatch --array=3 array.sh STUDY OUT 16`). Threads: SLURM_CPUS_PER_TASK (default 1).
# A task whose folder already holds a log continues it with --resume, so a requeued
# (preempted, node failure, time limit) or resubmitted task picks up where it stopped and ends
# exactly as an uninterrupted one. REHABTUNE names the binary (default: rehabtune on PATH).
#SBATCH --job-name=rehabtune
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
study=${1:?usage: sbatch --array=1-N array.sh STUDY OUT [N]}
out=${2:?usage: sbatch --array=1-N array.sh STUDY OUT [N]}
k=${SLURM_ARRAY_TASK_ID:?not a task of a Slurm job array}
n=${3:-${SLURM_ARRAY_TASK_COUNT:?not a task of a Slurm job array}}
dir="$out/shard-$k-of-$n"
resume=()
if [ -f "$dir/evaluations.jsonl" ]; then
  resume=(--resume)
fi
echo "rehabtune shard $k/$n of $study on $(hostname), ${SLURM_CPUS_PER_TASK:-1} threads ${resume[*]}"
exec "${REHABTUNE:-rehabtune}" study "$study" --shard "$k/$n" --out "$dir" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --no-plots "${resume[@]}"
