#!/usr/bin/env bash
# Agent steps/s of the lockstep engine, 32 learners on 2 threads (benches/learner_step),
# side by side in one run: commit ea6542c (the engine when issue 10 was filed; a git
# worktree) and this checkout under each instruction-set/lane-width choice the CPU has,
# alternating so that drift of a shared machine hits both. Prints one line per measurement
# and the ratios to ea6542c's mean.
#
#   bash experiments/speed/learner_step.sh            # worktree in /tmp/cqlarm-ea6542c
#   OLD=/path/to/worktree ROUNDS=2 bash experiments/speed/learner_step.sh
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
OLD="${OLD:-/tmp/cqlarm-ea6542c}"
ROUNDS="${ROUNDS:-2}"
FILTER='engine_threads_2/32$'
[ -d "$OLD" ] || git -C "$ROOT" worktree add --detach "$OLD" ea6542c >/dev/null
echo "== $(date -u +%FT%TZ) $(lscpu | sed -n 's/^Model name:\s*//p') nproc=$(nproc)"
(cd "$OLD" && cargo bench --bench learner_step --no-run 2>&1 | tail -1)
(cd "$ROOT" && cargo bench --bench learner_step --no-run 2>&1 | tail -1)
# Every choice this CPU can run, from the calibration line of `sweep --dry-run`.
CHOICES="${CHOICES:-$(cd "$ROOT" && cargo run --release -q -- sweep --seeds 1 --out /tmp/cqlarm-dry --dry-run 2>/dev/null \
  | sed -n 's/^simd: .*measured: //p' | tr ',' '\n' | awk '{print $1}' | grep -v '^generic' | tr '\n' ' ')}"
echo "choices: $CHOICES"
# One criterion run: prints "<label> <agent steps/s>" (the middle estimate of thrpt).
bench() {
  local label="$1" dir="$2"; shift 2
  local line
  line=$(cd "$dir" && env "$@" cargo bench --bench learner_step -- "$FILTER" 2>&1 | grep -A2 -E '^engine_threads_2/32( |$)' | grep thrpt | tail -1)
  echo "$label $(echo "$line" | sed -E 's/.*\[[^ ]+ [^ ]+ ([^ ]+) ([KMG]?)elem\/s.*/\1 \2/' | awk '{m=($2=="K")?1e3:($2=="M")?1e6:($2=="G")?1e9:1; printf "%.0f", $1*m}')"
}
RESULTS=$(mktemp)
for r in $(seq "$ROUNDS"); do
  bench ea6542c "$OLD" X=1 | tee -a "$RESULTS"
  for c in $CHOICES; do
    if [ "$c" = measured ]; then bench "head" "$ROOT" X=1; else bench "head-$c" "$ROOT" CQLARM_SIMD="$c"; fi | tee -a "$RESULTS"
  done
done
echo "== mean agent steps/s and ratio to ea6542c"
awk '{s[$1]+=$2; n[$1]++} END {base=s["ea6542c"]/n["ea6542c"]; for (k in s) printf "%-20s %10.0f  %.2fx\n", k, s[k]/n[k], s[k]/n[k]/base}' "$RESULTS" | sort
