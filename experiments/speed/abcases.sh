#!/usr/bin/env bash
# Two builds of a criterion bench (arm_step, learner_step, …) side by side on several cases at
# once: the two bench binaries run alternately, pairs in ABBA order (A B, B A, …), each run
# filtered by one regex; then per case the mean throughput of each, B/A, the median and range
# of the paired ratios and how many pairs B led. ab.sh does one learner_step case; this one
# any bench and any number of cases, as the ninth pass measured.
#
# A bench binary is what `cargo bench --bench <name> --no-run` names (under
# target/release/deps/); copy it aside before building the other commit.
#
#   bash experiments/speed/abcases.sh <bench A> <bench B> '<criterion filter>' [pairs (6)]
#   bash experiments/speed/abcases.sh /tmp/arm_step-old /tmp/arm_step-new 'lanes_f32/threads_(1|2)/(1|16384)$' 8
#   bash experiments/speed/abcases.sh /tmp/learner-old /tmp/learner-new '^engine(_phase2)?_threads_(1/1|2/32)$'
set -euo pipefail
A="${1:?bench binary A}"; B="${2:?bench binary B}"; FILTER="${3:?a criterion filter}"; PAIRS="${4:-6}"
RESULTS=$(mktemp)
# One criterion run: "<case> <throughput in millions/s>" per case, from the first thrpt line
# after each case's name (the second is the change against criterion's saved baseline).
run() {
  "$1" --bench "$FILTER" 2>&1 | awk '
    /^[a-z_0-9]+\/[^ ]+/ { name = $1; seen = 0 }
    /thrpt:/ && !seen { v = $4; u = $5; m = (u ~ /^G/) ? 1e3 : (u ~ /^M/) ? 1 : (u ~ /^K/) ? 1e-3 : 1e-6; print name, v * m; seen = 1 }'
}
echo "== $(date -u +%FT%TZ) $(lscpu | sed -n 's/^Model name:\s*//p') nproc=$(nproc); $FILTER; $PAIRS pairs"
for i in $(seq "$PAIRS"); do
  if [ $((i % 2)) = 1 ]; then order="A B"; else order="B A"; fi
  for who in $order; do
    if [ "$who" = A ]; then bin="$A"; else bin="$B"; fi
    run "$bin" | sed "s/^/$i $who /" | tee -a "$RESULTS"
  done
done
python3 - "$RESULTS" <<'PY'
import collections, statistics as st, sys
runs = collections.defaultdict(dict)
for line in open(sys.argv[1]):
    pair, who, case, v = line.split()
    runs[case].setdefault(int(pair), {})[who] = float(v)
for case, pairs in runs.items():
    both = [p for p in pairs.values() if "A" in p and "B" in p]
    r = [p["B"] / p["A"] for p in both]
    a, b = st.mean(p["A"] for p in both), st.mean(p["B"] for p in both)
    print(f"{case}: mean A {a:.4g}, B {b:.4g} M/s: B/A {b / a:.3f}; paired median {st.median(r):.3f}, "
          f"range {min(r):.3f}-{max(r):.3f}; B ahead in {sum(x > 1 for x in r)} of {len(r)}")
PY
