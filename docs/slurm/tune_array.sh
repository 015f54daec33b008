#!/bin/bash
# A tuning job's multi-starts spread over a Slurm array (docs/TUNING.md, "Sweeps larger than one machine").
# Each array task runs one deterministic shard (starts s = i, i+N, ...) into its own run directory; a
# task that was preempted or requeued continues its own journal instead of starting again. Merge when
# all tasks are done, e.g. with a dependent job (the logs/ folder of --output must exist; docs/TUNING.md
# has the recipe as the test tests/slurm/slurm_array_test.sh runs it on a real Slurm):
#   jid=$(sbatch --parsable docs/slurm/tune_array.sh)
#   sbatch --dependency=afterok:$jid --wrap "flexarm merge results/paper_ct_pid-shard*of8 --out results/paper_ct_pid-merged"
#SBATCH --job-name=flexarm-tune
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=logs/flexarm-tune-%A_%a.out
set -euo pipefail

JOB=${JOB:-problems/tune/paper_ct_pid.yaml}
N=${SLURM_ARRAY_TASK_COUNT:?run as an array job}
I=${SLURM_ARRAY_TASK_ID:?run as an array job}
OUT=results/$(basename "$JOB" .yaml)-shard${I}of${N}

if [ -f "$OUT/summary.json" ]; then
  echo "$OUT: already finished"; exit 0
fi
if [ -f "$OUT/journal.jsonl" ]; then
  exec flexarm tune --resume "$OUT" --threads "$SLURM_CPUS_PER_TASK" --progress none
fi
exec flexarm tune "$JOB" --shard "$I/$N" --threads "$SLURM_CPUS_PER_TASK" --out "$OUT" --progress none
