#!/usr/bin/env bash
# Whole-command comparison: `sweep --seeds 32 --ablation baseline --scale paper` on a
# reduced schedule (20 + 10 cycles, a tenth of the paper's 300), commit ea6542c's binary
# and this checkout's, alternating ROUNDS times in one run (a shared machine drifts), with
# the wall time, the CPU seconds and the bytes written of each (/usr/bin/time: "File system
# outputs" × 512). CPU seconds per agent step leave out the threads' idle waiting (a cycle
# ends for the whole engine only when its slowest group has finished it), but not the
# host's drift: run experiments/speed/monitor.sh beside it to see both.
# ea6542c gets the shared parameter set through --set (its defaults were older ones).
#
#   OLD_BIN=/path/to/ea6542c/cqlarm NEW_BIN=target/release/cqlarm bash experiments/speed/sweeps.sh
#
# ORDER names the runs in turn ("old head" by default, ROUNDS times); "head old old head"
# is an ABBA design, which cancels a drift of the host that is linear in time. "prev" runs
# PREV_BIN, a third binary of the same parameters as the head (an earlier head), on
# PREV_SIMD where set (an earlier head's own best choice), else the head's.
# CYCLES=" " runs the paper's full schedule.
set -euo pipefail
OLD_BIN="${OLD_BIN:?the ea6542c binary}"
NEW_BIN="${NEW_BIN:-target/release/cqlarm}"
ROUNDS="${ROUNDS:-2}"
ORDER="${ORDER:-$(for r in $(seq "$ROUNDS"); do printf 'old head '; done)}"
CYCLES="${CYCLES:---cycles-elemental 20 --cycles-composite 10}"
OUT="${OUT:-/tmp/cqlarm-sweeps}"
# Every run of the head (and prev) on one instruction set and lane width: the choice the
# head's calibration makes now, unless CQLARM_SIMD is set. A process's own start-up
# calibration can pick another under load, and the learner's code is then slower (AVX-512
# at 8 lanes: 5-13 % on the Xeon of 2026-12-15; results never change). ea6542c ignores it.
export CQLARM_SIMD="${CQLARM_SIMD:-$("$NEW_BIN" sweep --seeds 1 --out /tmp/cqlarm-dry --dry-run 2>/dev/null | sed -n 's/^simd: \([a-z0-9]*\).*/\1/p')}"
echo "== $(date -u +%FT%TZ) $(lscpu | sed -n 's/^Model name:\s*//p') nproc=$(nproc); CQLARM_SIMD=$CQLARM_SIMD; $CYCLES"
one() {
  local label="$1" bin="$2"; shift 2
  rm -rf "$OUT/$label"
  /usr/bin/time -f "%e %O %U %S" -o "$OUT/$label.time" "$bin" sweep --seeds 32 --ablation baseline --scale paper $CYCLES --quiet --out "$OUT/$label" "$@" >/dev/null
  read -r secs outs user sys < "$OUT/$label.time"
  local steps
  steps=$(awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="agent_steps") c=i} NR>1{s+=$c} END{print s}' "$OUT/$label/summary.csv")
  echo "$label seconds=$secs cpu_seconds=$(awk -v u="$user" -v s="$sys" 'BEGIN {print u + s}') bytes_written=$((outs * 512)) agent_steps=$steps"
}
mkdir -p "$OUT"
declare -A n=([old]=0 [head]=0 [prev]=0)
for who in $ORDER; do
  n[$who]=$((n[$who] + 1))
  case "$who" in
    old) one "ea6542c-${n[old]}" "$OLD_BIN" --set learner.sigma=0.3 --set learner.gating_rate=0.03 --set learner.bias_rate=0.005 --set learner.q_rate=0.3 ;;
    head) one "head-${n[head]}" "$NEW_BIN" ;;
    prev) CQLARM_SIMD="${PREV_SIMD:-$CQLARM_SIMD}" one "prev-${n[prev]}" "${PREV_BIN:?PREV_BIN, the earlier head binary}" ;;
    *) echo "ORDER names old, head or prev, not '$who'" >&2; exit 2 ;;
  esac
done
