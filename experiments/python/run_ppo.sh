#!/usr/bin/env bash
# The flat-PPO runs of experiments/python/README.md, one after another on one core:
#   bash experiments/python/run_ppo.sh CORE TASK STEPS SEED [SEED ...]
# e.g. `run_ppo.sh 1 T1 6000000 9 10 11`. Settings: hidden 256, 10 epochs, γ 0.999, entropy 0.03 (calibrated
# on T1, seeds 0-8). Results: $OUT/ppo-<task>-seed<s>.jsonl, a line per greedy evaluation. A run whose file
# already ends with its last evaluation is skipped, and an unfinished one resumes from its checkpoint
# ($OUT/checkpoints/, saved every 50 updates; bit-identical to an unbroken run): run the same line again.
# TRAIN_ON=T1,T2,T3,C1,C2,C3 learns those tasks together (flat_ppo.py --train-on), TASK's greedy success
# in the usual keys and every one's in `greedy_by_task`; give such runs their own OUT.
set -euo pipefail

main() {  # the whole script is read before it runs, so editing this file cannot disturb a running one
  local here py out core=$1 task=$2 steps=$3 seed f
  shift 3
  here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
  py="${VENV:-/tmp/pyv}/bin/python"
  out="${OUT:-$here/results}"
  mkdir -p "$out/checkpoints"
  export XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
  for seed in "$@"; do
    f="$out/ppo-$task-seed$seed.jsonl"
    if [[ -s $f ]] && tail -1 "$f" | grep -q "\"env_steps\": $(( steps / 8192 * 8192 ))"; then echo "done: $f"; continue; fi
    taskset -c "$core" "$py" "$here/flat_ppo.py" --task "$task" --seed "$seed" --steps "$steps" \
      --hidden 256 --epochs 10 --gamma 0.999 --ent 0.03 --evals 12 \
      ${TRAIN_ON:+--train-on "$TRAIN_ON"} \
      --checkpoint "$out/checkpoints/ppo-$task-seed$seed.pkl" > "$f.part" 2> "$out/ppo-$task-seed$seed.log"
    mv "$f.part" "$f"
    rm -f "$out/checkpoints/ppo-$task-seed$seed.pkl"
  done
}

main "$@"
