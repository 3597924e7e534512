#!/usr/bin/env bash
# Side-by-side physics throughput: the peers (gymnasium, EnvPool, gymnax, MuJoCo; see
# run_all.sh) and cqlarm's arm_step bench, one after the other in one run on this machine,
# then a table of RK4 steps/s and ratios (compare.py). One RK4 step there = one substep here.
#
#   bash experiments/peers/compare.sh            # ~4 s per timed repeat
#   SECONDS_PER_REPEAT=1 bash experiments/peers/compare.sh
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
OUT_DIR="${OUT_DIR:-/tmp/peers-results}"
mkdir -p "$OUT_DIR"
echo "== $(date -u +%FT%TZ) $(lscpu | sed -n 's/^Model name:\s*//p') nproc=$(nproc) load $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$OUT_DIR/machine.txt"
OUT_DIR="$OUT_DIR" bash "$HERE/run_all.sh"
(cd "$ROOT" && cargo bench --bench arm_step 2>&1 | tee "$OUT_DIR/arm_step.txt" | grep -E '^(reference|lanes)|thrpt' || true)
# The Python face's Rust core alone (cqlarm::env), between the kernel and the Python loop.
(cd "$ROOT" && cargo bench --bench env_step 2>&1 | tee "$OUT_DIR/env_step.txt" | grep -E '^env_step|thrpt' || true)
python3 "$HERE/compare.py" "$OUT_DIR/results.jsonl" "$ROOT/target/criterion" | tee "$OUT_DIR/compare.md"
