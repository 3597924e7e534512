#!/usr/bin/env bash
# The flat-PPO runs of experiments/python/README.md, one after another on one core:
#   bash experiments/python/run_ppo.sh CORE TASK STEPS SEED [SEED ...]
# e.g. `run_ppo.sh 1 T1 6000000 4 5 6`. Settings: hidden 256, 10 epochs, γ 0.999 (calibrated on seeds 0-3,
# T1). Results: $OUT/ppo-<task>-seed<s>.jsonl, a line per greedy evaluation; a run whose file
# already ends with its last evaluation is skipped (resume by running the same line again).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="${VENV:-/tmp/pyv}/bin/python"
OUT="${OUT:-$HERE/results}"
core=$1 task=$2 steps=$3; shift 3
mkdir -p "$OUT"
export XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
for seed in "$@"; do
  f="$OUT/ppo-$task-seed$seed.jsonl"
  if [[ -s $f ]] && tail -1 "$f" | grep -q "\"env_steps\": $(( steps / 8192 * 8192 ))"; then echo "done: $f"; continue; fi
  taskset -c "$core" "$PY" "$HERE/flat_ppo.py" --task "$task" --seed "$seed" --steps "$steps" --hidden 256 --epochs 10 --gamma 0.999 --evals 12 \
    > "$f.part" 2> "$OUT/ppo-$task-seed$seed.log"
  mv "$f.part" "$f"
done
