#!/usr/bin/env bash
# Agent steps/s of the lockstep engine, 32 learners on 2 threads (benches/learner_step),
# side by side in one run: commit ea6542c (the engine when issue 10 was filed; a git
# worktree) and this checkout under each instruction-set/lane-width choice the CPU has,
# alternating so that drift of a shared machine hits both. Prints one line per measurement
# and the ratios to ea6542c's mean, for each bench group (`engine`: phase 1 from the
# initial tables; `engine_phase2`: phase 2; `engine_spread`: phase 1 at β = 200 over a
# trained learner's spread of Q-values; see the bench's header).
#
# The worktree gets this checkout's bench source, adapted to ea6542c's API (two names), so
# that both measure the same thing; `git -C $OLD checkout benches` undoes it.
#
#   bash experiments/speed/learner_step.sh            # worktree in /tmp/cqlarm-ea6542c
#   OLD=/path/to/worktree ROUNDS=2 BENCH_GROUPS=engine CHOICES=measured bash experiments/speed/learner_step.sh
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
OLD="${OLD:-/tmp/cqlarm-ea6542c}"
ROUNDS="${ROUNDS:-2}"
BENCH_GROUPS="${BENCH_GROUPS:-engine engine_phase2 engine_spread}"
[ -d "$OLD" ] || git -C "$ROOT" worktree add --detach "$OLD" ea6542c >/dev/null
sed -e 's/use cqlarm::experiment::{Experiment, Scale};/use cqlarm::experiment::{Ablation, Experiment, Scale};/' \
    -e 's/Experiment::baseline(Scale::Paper)/Experiment::new(Ablation::Baseline, Scale::Paper)/' \
    -e 's/engine\.run_periods(\([A-Z0-9]*\)))\.unwrap()/engine.run_periods(\1))/' \
    "$ROOT/benches/learner_step.rs" > "$OLD/benches/learner_step.rs"
echo "== $(date -u +%FT%TZ) $(lscpu | sed -n 's/^Model name:\s*//p') nproc=$(nproc)"
(cd "$OLD" && cargo bench --bench learner_step --no-run 2>&1 | tail -1)
(cd "$ROOT" && cargo bench --bench learner_step --no-run 2>&1 | tail -1)
# Every choice this CPU can run, from the calibration line of `sweep --dry-run`.
CHOICES="${CHOICES:-$(cd "$ROOT" && cargo run --release -q -- sweep --seeds 1 --out /tmp/cqlarm-dry --dry-run 2>/dev/null \
  | sed -n 's/^simd: .*measured: //p' | tr ',' '\n' | awk '{print $1}' | grep -v '^generic' | tr '\n' ' ')}"
echo "choices: $CHOICES"
# One criterion run of group $2: prints "<group> <label> <agent steps/s>" (the middle
# estimate of thrpt).
bench() {
  local label="$1" group="$2" dir="$3"; shift 3
  local line
  line=$(cd "$dir" && env "$@" cargo bench --bench learner_step -- "^${group}_threads_2/32\$" 2>&1 | grep -A2 -E "^${group}_threads_2/32( |\$)" | grep thrpt | tail -1)
  echo "$group $label $(echo "$line" | sed -E 's/.*\[[^ ]+ [^ ]+ ([^ ]+) ([KMG]?)elem\/s.*/\1 \2/' | awk '{m=($2=="K")?1e3:($2=="M")?1e6:($2=="G")?1e9:1; printf "%.0f", $1*m}')"
}
RESULTS=$(mktemp)
for r in $(seq "$ROUNDS"); do
  for g in $BENCH_GROUPS; do
    bench ea6542c "$g" "$OLD" X=1 | tee -a "$RESULTS"
    for c in $CHOICES; do
      if [ "$c" = measured ]; then bench head "$g" "$ROOT" X=1; else bench "head-$c" "$g" "$ROOT" CQLARM_SIMD="$c"; fi | tee -a "$RESULTS"
    done
  done
done
echo "== mean agent steps/s and ratio to ea6542c, per group"
awk '{k=$1" "$2; s[k]+=$3; n[k]++} END {for (k in s) {split(k, p, " "); base=s[p[1]" ea6542c"]/n[p[1]" ea6542c"]; printf "%-14s %-20s %10.0f  %.2fx\n", p[1], p[2], s[k]/n[k], s[k]/n[k]/base}}' "$RESULTS" | sort
