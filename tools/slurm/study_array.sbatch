#!/bin/bash
# A tankdyn design study as a Slurm job array: one shard per array task (docs/studies.md).
#
#   sbatch --array=0-31 tools/slurm/study_array.sbatch STUDY.toml OUT_DIR
#   tankdyn study merge STUDY.toml --out OUT_DIR        # when every task has finished
#
# Each task runs the cases with index mod N = i - 1 (i = task id + 1, N = the array's size) into
# OUT_DIR/shard-i-of-N on the task's cores. --resume keeps the finished cases of a task that
# was requeued or killed at its time limit; resubmitting the same array finishes the study.
#SBATCH --job-name=tankdyn-study
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=1G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=tankdyn-study-%A_%a.out
set -euo pipefail
study=${1:?usage: sbatch --array=0-(N-1) study_array.sbatch STUDY.toml OUT_DIR}
out=${2:?usage: sbatch --array=0-(N-1) study_array.sbatch STUDY.toml OUT_DIR}
i=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0} + 1))
n=${SLURM_ARRAY_TASK_COUNT:?run as an array job (sbatch --array=...)}
# the first start of a task writes a fresh shard; a requeued one continues it
resume=()
if [ -f "$out/shard-$i-of-$n/rows.jsonl" ]; then resume=(--resume); fi
exec tankdyn study run "$study" --out "$out" --shard "$i/$n" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet "${resume[@]}"
