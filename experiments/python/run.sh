#!/usr/bin/env bash
# The flat-DQN runs of experiments/python/README.md: T1 and C1, seeds 0 and 1, 4M env steps
# each, two at a time (one per core), in the peers' venv (jax, optax; cqlarm installed there by
# experiments/peers/run_all.sh). Results: $OUT/<task>-seed<s>.jsonl.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="${VENV:-/tmp/peers-venv}/bin/python"
OUT="${OUT:-$HERE/results/dqn}"
STEPS="${STEPS:-4000000}"
mkdir -p "$OUT"
export XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
run() { taskset -c "$1" "$PY" "$HERE/flat_dqn.py" --task "$2" --seed "$3" --steps "$STEPS" > "$OUT/$2-seed$3.jsonl" 2> "$OUT/$2-seed$3.log"; }
run 0 C1 0 & run 1 C1 1 & wait
run 0 T1 0 & run 1 T1 1 & wait
