#!/usr/bin/env bash
# Is the work tree's engine as fast as BASE's? Builds BASE (default: the last commit that
# experiments/speed/README.md records as timed, its `regress-base:` line) and the work tree,
# then runs, interleaved in ABBA pairs on this machine:
#   - a 16-learner paper-parameter sweep (--seeds 16 --scale paper --trials-per-cycle 500
#     --cycles-elemental 40 --cycles-composite 10), agent steps per second of wall time;
#   - benches/learner_step at 1 learner on 1 thread and 32 learners on 2 threads, phase 1
#     and phase 2.
# It prints one line per figure: work tree / BASE (the median of the paired ratios), their
# range, how many pairs the work tree led, and the CPU. First, where valgrind is installed, it
# counts the instructions each binary executes per agent step (cachegrind, one learner on one
# thread: the marginal count between a small and the full schedule), a figure the host's noise
# does not reach: on a shared 2-core machine the timed pairs scatter by ±20 %, so a few per
# cent of extra work shows up in the count long before it shows up in the times. Run it after any change to
# src/engine, src/learner, src/arm, src/cmac or src/simd (docs/tests.md); record its output
# in experiments/speed/README.md with the commit.
#
# Both binaries' sweeps train the same learners: BASE's gets the work tree's parameter set
# through --set wherever the two binaries' defaults differ (pin.py; learner_step cannot be
# given it, and trains each binary's compiled-in set), and both run on one instruction set and
# lane width, the work tree's start-up choice, pinned by CQLARM_SIMD (so a group's 8-lane twin,
# Chosen::for_arms, is off in both: the kernels are compared like for like). The sweeps' agent
# steps are compared: if they differ, the learners are not the same and the line says so.
#
#   bash experiments/speed/regress.sh              # against the README's last timed commit
#   bash experiments/speed/regress.sh 336476c      # against any commit
#   PAIRS=8 bash experiments/speed/regress.sh      # more pairs (default 4: ≈ 7 minutes, 3 of them counting)
#
# Built binaries are kept in $WORK/bin/<commit>/ (a second run against the same BASE builds
# only the work tree); the builds share this checkout's target directory.
set -euo pipefail
root="$(git rev-parse --show-toplevel)"
cd "$root"
base_ref="${1:-$(sed -n 's/^<!-- regress-base: \([0-9a-f]*\) .*/\1/p' experiments/speed/README.md | tail -1)}"
[ -n "$base_ref" ] || { echo "regress.sh: no BASE given and no 'regress-base:' line in experiments/speed/README.md" >&2; exit 2; }
base="$(git rev-parse --verify --quiet "$base_ref^{commit}")" || { echo "regress.sh: '$base_ref' is not a commit here" >&2; exit 2; }
PAIRS="${PAIRS:-4}"
WORK="${WORK:-/tmp/cqlarm-regress}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
FILTER='^engine(_phase2)?_threads_(1/1|2/32)$'
SWEEP=(--seeds 16 --scale paper --trials-per-cycle 500 --cycles-elemental 40 --cycles-composite 10 --quiet)
mkdir -p "$WORK/bin"

# build <source dir> <into>: the cqlarm binary and the learner_step bench binary.
build() {
  local src="$1" into="$2"
  mkdir -p "$into"
  (cd "$src" && cargo build --release --bin cqlarm -q)
  cp "$CARGO_TARGET_DIR/release/cqlarm" "$into/cqlarm"
  (cd "$src" && cargo bench --bench learner_step --no-run -q --message-format=json) |
    python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "learner_step" and m.get("executable"):
        print(m["executable"])' | tail -1 | xargs -I{} cp {} "$into/learner_step"
}
short="$(git rev-parse --short "$base")"
if [ ! -x "$WORK/bin/$base/learner_step" ]; then
  echo "building $short (BASE) in a worktree"
  tree="$WORK/tree-$base"
  [ -d "$tree" ] || git worktree add --detach -q "$tree" "$base"
  build "$tree" "$WORK/bin/$base"
  git worktree remove --force "$tree"
fi
label="$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src kernels benches build.rs Cargo.toml Cargo.lock || echo '+changes')"
echo "building the work tree ($label)"
build "$root" "$WORK/bin/work"
A="$WORK/bin/$base"; B="$WORK/bin/work"

export CQLARM_SIMD="${CQLARM_SIMD:-$("$B/cqlarm" sweep --seeds 1 --out "$WORK/dry" --dry-run 2>/dev/null | sed -n 's/^simd: \([a-z0-9]*\).*/\1/p')}"
cpu="$(lscpu | sed -n 's/^Model name:\s*//p'), family $(lscpu | sed -n 's/^CPU family:\s*//p') model $(lscpu | sed -n 's/^Model:\s*//p'), $(nproc) cores, CQLARM_SIMD=$CQLARM_SIMD"

# The work tree's parameter set for BASE (pin.py: a one-trial sweep of each, compared).
# PIN=0 leaves each binary its own defaults (then the learners may differ, and the line says so).
pin=()
[ "${PIN:-1}" = 0 ] || mapfile -t pin < <(python3 experiments/speed/pin.py "$A/cqlarm" "$B/cqlarm" "$WORK")
echo "== $(date -u +%FT%TZ) $short (A) against the work tree $label (B); $cpu; $PAIRS ABBA pairs"
[ "${#pin[@]}" -eq 0 ] || echo "BASE runs with the work tree's parameters: ${pin[*]} (its sweeps; learner_step trains each binary's compiled-in paper set, which --set cannot reach)"

results="$WORK/results.txt"; : > "$results"

# agent_steps <sweep dir>: its learners' agent steps, summed (summary.csv).
agent_steps() { awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="agent_steps") c=i} NR>1{s+=$c} END{print s}' "$1/summary.csv"; }

# instructions <bin dir> <tag> <seeds> <trials a cycle> <elemental cycles> <composite cycles> [--set …]:
# "<instructions> <agent steps>" of a sweep on one thread under cachegrind. Valgrind runs no
# AVX-512, so an avx512 choice is counted at avx2 (both binaries alike).
vg_simd="${CQLARM_SIMD/avx512/avx2}"
instructions() {
  local bin="$1" tag="$2" seeds="$3" tpc="$4" ce="$5" cc="$6"; shift 6
  rm -rf "$WORK/vg-$tag"
  CQLARM_SIMD="$vg_simd" RAYON_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
    "$bin/cqlarm" sweep --seeds "$seeds" --scale paper --trials-per-cycle "$tpc" --cycles-elemental "$ce" --cycles-composite "$cc" \
    --quiet --out "$WORK/vg-$tag" "$@" 2>&1 >/dev/null | sed -n 's/.*I *refs: *//p' | tr -d ,
  agent_steps "$WORK/vg-$tag"
}
if command -v valgrind >/dev/null; then
  # A lone learner (the width-1 path) and 4 learners in one group (the lanes), each at a small
  # schedule and the sweep's; the two binaries at once (the counts do not depend on the timing).
  for seeds in 1 4; do
    for sched in "small 100 3 1" "full 500 40 10"; do
      set -- $sched
      instructions "$A" "A-$seeds-$1" "$seeds" "$2" "$3" "$4" "${pin[@]}" > "$WORK/vg-A-$seeds-$1.txt" &
      instructions "$B" "B-$seeds-$1" "$seeds" "$2" "$3" "$4" > "$WORK/vg-B-$seeds-$1.txt"; wait
    done
    for who in A B; do
      echo "0 $who instructions_per_step_$seeds $(cat "$WORK/vg-$who-$seeds-small.txt" "$WORK/vg-$who-$seeds-full.txt" | tr '\n' ' ')" >> "$results"
    done
  done
  echo "instructions counted ($(date -u +%T))"
else
  echo "instructions_per_step: not counted (no valgrind here; Debian's valgrind package has it)"
fi
sweep() {
  local who="$1" bin="$2"; shift 2
  rm -rf "$WORK/sweep-$who"
  /usr/bin/time -f "%e" -o "$WORK/time-$who" "$bin/cqlarm" sweep "${SWEEP[@]}" --out "$WORK/sweep-$who" "$@" >/dev/null
  local steps
  steps=$(agent_steps "$WORK/sweep-$who")
  echo "sweep_16_seeds $(awk -v s="$steps" -v t="$(cat "$WORK/time-$who")" 'BEGIN {print s / t / 1e6}') $steps"
}
bench() {
  "$1/learner_step" --bench "$FILTER" 2>&1 | awk '
    /^[a-z_0-9]+\/[^ ]+/ { name = $1; seen = 0 }
    /thrpt:/ && !seen { v = $4; u = $5; m = (u ~ /^G/) ? 1e3 : (u ~ /^M/) ? 1 : (u ~ /^K/) ? 1e-3 : 1e-6; print name, v * m; seen = 1 }'
}
for i in $(seq "$PAIRS"); do
  order="A B"; [ $((i % 2)) = 0 ] && order="B A"
  for who in $order; do
    if [ "$who" = A ]; then sweep A "$A" "${pin[@]}"; else sweep B "$B"; fi | sed "s/^/$i $who /" >> "$results"
  done
  for who in $order; do
    if [ "$who" = A ]; then bench "$A"; else bench "$B"; fi | sed "s/^/$i $who /" >> "$results"
  done
  echo "pair $i of $PAIRS done ($(date -u +%T))"
done
python3 - "$results" "$short" "$cpu" "$label" <<'PY'
import collections, statistics as st, sys
runs, steps = collections.defaultdict(lambda: collections.defaultdict(dict)), collections.defaultdict(set)
counts = collections.defaultdict(dict)
for line in open(sys.argv[1]):
    pair, who, case, value, *rest = line.split()
    if case.startswith("instructions_per_step"):
        counts[case][who] = [int(x) for x in [value, *rest]]
        continue
    runs[case][int(pair)][who] = float(value)
    if rest:
        steps[who].add(rest[0])
for case, c in counts.items():
    # Marginal: (full - small) instructions over (full - small) agent steps.
    per = {w: (x[2] - x[0]) / (x[3] - x[1]) for w, x in c.items()}
    note = "" if c["A"][1::2] == c["B"][1::2] else "; NOT the same learners (agent steps differ)"
    n = case.rsplit("_", 1)[1]
    print(f"{case}: B/A {per['B'] / per['A']:.4f} (A {per['A']:.0f}, B {per['B']:.0f} a step; start-up and "
          f"the small schedule A {c['A'][0] / 1e9:.3f}e9, B {c['B'][0] / 1e9:.3f}e9; cachegrind, {n} learner{'s' * (n != '1')}, "
          f"1 thread){note}; {sys.argv[2]} vs {sys.argv[4]}")
for case, pairs in runs.items():
    both = [p for p in pairs.values() if "A" in p and "B" in p]
    r = [p["B"] / p["A"] for p in both]
    a, b = st.mean(p["A"] for p in both), st.mean(p["B"] for p in both)
    note = ""
    if case.startswith("sweep") and steps["A"] != steps["B"]:
        note = f"; NOT the same learners (agent steps {sorted(steps['A'])} vs {sorted(steps['B'])})"
    print(f"{case}: B/A {st.median(r):.3f} (range {min(r):.3f}-{max(r):.3f}, B ahead in {sum(x > 1 for x in r)} of {len(r)}; "
          f"A {a:.4g}, B {b:.4g} M/s){note}; {sys.argv[2]} vs {sys.argv[4]} on {sys.argv[3]}")
PY
