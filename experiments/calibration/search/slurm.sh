#!/usr/bin/env bash
# Several workers of the fidelity search on a Slurm cluster, sharing one study:
#   sbatch --array=0-7 experiments/calibration/search/slurm.sh
# Each array task is one worker: it asks the study (SQLite, on a file system every node
# sees) for the next candidate, runs its sweep on the task's CPUs and reports back. A task
# that is requeued or killed leaves its trial to the stale-heartbeat retry, and the retry's
# sweep continues from its checkpoints. Keep the workers few (SQLite locks the whole file on
# a write; past a dozen, use a PostgreSQL URL with --storage).
#SBATCH --job-name=cqlarm-search
#SBATCH --cpus-per-task=8
#SBATCH --time=08:00:00
#SBATCH --requeue
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-$(dirname "$0")/../../..}"
exec python3 experiments/calibration/search/search.py run \
  --threads "${SLURM_CPUS_PER_TASK:-2}" \
  --runs "runs/search" \
  "$@"
