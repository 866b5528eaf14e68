#!/bin/bash
# A planned study as a Slurm job array: array task K runs line K of PLAN/jobs.txt.
#   softcontact study SCENE --plan PLAN [knobs…]
#   sbatch --array=1-$(wc -l < PLAN/jobs.txt) scripts/study.sbatch PLAN
#   softcontact study --collect PLAN        # after the array finishes
# PLAN must be on a file system every node sees. A job already done is skipped, so the whole array
# (or only the tasks `--collect` names) can be submitted again.
#SBATCH --job-name=softcontact-study
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=softcontact-study-%A_%a.out
set -euo pipefail
plan=${1:?usage: sbatch --array=1-N scripts/study.sbatch PLAN_DIR}
task=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (submit with sbatch --array=1-N)}
line=$(sed -n "${task}p" "$plan/jobs.txt")
if [ -z "$line" ]; then
  echo "softcontact: $plan/jobs.txt has no line $task (it has $(wc -l < "$plan/jobs.txt"))" >&2
  exit 2
fi
exec bash -c "$line"
