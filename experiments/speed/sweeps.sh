#!/usr/bin/env bash
# Whole-command comparison: `sweep --seeds 32 --ablation baseline --scale paper` on a
# reduced schedule (20 + 10 cycles, a tenth of the paper's 300), commit ea6542c's binary
# and this checkout's, alternating ROUNDS times in one run (a shared machine drifts), with
# the wall time and the bytes written of each (/usr/bin/time: "File system outputs" × 512).
# ea6542c gets the shared parameter set through --set (its defaults were older ones).
#
#   OLD_BIN=/path/to/ea6542c/cqlarm NEW_BIN=target/release/cqlarm bash experiments/speed/sweeps.sh
set -euo pipefail
OLD_BIN="${OLD_BIN:?the ea6542c binary}"
NEW_BIN="${NEW_BIN:-target/release/cqlarm}"
ROUNDS="${ROUNDS:-2}"
CYCLES="${CYCLES:---cycles-elemental 20 --cycles-composite 10}"
OUT="${OUT:-/tmp/cqlarm-sweeps}"
echo "== $(date -u +%FT%TZ) $(lscpu | sed -n 's/^Model name:\s*//p') nproc=$(nproc); $CYCLES"
one() {
  local label="$1" bin="$2"; shift 2
  rm -rf "$OUT/$label"
  /usr/bin/time -f "%e %O" -o "$OUT/$label.time" "$bin" sweep --seeds 32 --ablation baseline --scale paper $CYCLES --quiet --out "$OUT/$label" "$@" >/dev/null
  read -r secs outs < "$OUT/$label.time"
  local steps
  steps=$(awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="agent_steps") c=i} NR>1{s+=$c} END{print s}' "$OUT/$label/summary.csv")
  echo "$label seconds=$secs bytes_written=$((outs * 512)) agent_steps=$steps"
}
mkdir -p "$OUT"
for r in $(seq "$ROUNDS"); do
  one "ea6542c-$r" "$OLD_BIN" --set learner.sigma=0.3 --set learner.gating_rate=0.03 --set learner.bias_rate=0.005 --set learner.q_rate=0.3
  one "head-$r" "$NEW_BIN"
done
