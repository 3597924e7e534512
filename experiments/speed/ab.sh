#!/usr/bin/env bash
# Two builds of benches/learner_step side by side: their bench binaries run alternately
# (A B, B A, A B, … : pairs in ABBA order, so that a drift of the host that is linear in time
# hits both alike) on one group at 32 learners and 2 threads, then the mean agent steps/s of
# each and the paired ratios B/A. For a change whose effect is a few per cent.
#
# A bench binary is what `cargo bench --bench learner_step --no-run` names (under
# target/release/deps/); copy it aside before building the other commit.
#
#   bash experiments/speed/ab.sh <bench A> <bench B> [group (engine)] [pairs (6)]
set -euo pipefail
A="${1:?bench binary A}"; B="${2:?bench binary B}"; GROUP="${3:-engine}"; PAIRS="${4:-6}"
# One criterion run: the middle estimate of its throughput, in agent steps/s.
run() {
  "$1" --bench "^${GROUP}_threads_2/32\$" 2>&1 | grep -A2 -E "^${GROUP}_threads_2/32( |\$)" | grep thrpt | head -1 |
    sed -E 's/.*\[[^ ]+ [^ ]+ ([^ ]+) ([KMG]?)elem\/s.*/\1 \2/' |
    awk '{m=($2=="K")?1e3:($2=="M")?1e6:($2=="G")?1e9:1; printf "%.0f", $1*m}'
}
echo "== $(date -u +%FT%TZ) $(lscpu | sed -n 's/^Model name:\s*//p') nproc=$(nproc); ${GROUP}_threads_2/32"
RESULTS=$(mktemp)
for i in $(seq "$PAIRS"); do
  if [ $((i % 2)) = 1 ]; then order="A B"; else order="B A"; fi
  for who in $order; do
    if [ "$who" = A ]; then v=$(run "$A"); else v=$(run "$B"); fi
    echo "$i $who $v" | tee -a "$RESULTS"
  done
done
awk '{v[$1,$2]=$3} END {
  for (i = 1; i <= '"$PAIRS"'; i++) { a += v[i,"A"]; b += v[i,"B"]; r = v[i,"B"] / v[i,"A"]; rs = rs sprintf(" %.3f", r); if (r > 1) ahead++ }
  printf "mean A %.0f, B %.0f agent steps/s: B/A %.3f; paired B/A:%s (B ahead in %d of %d)\n", a/'"$PAIRS"', b/'"$PAIRS"', b/a, rs, ahead, '"$PAIRS"'
}' "$RESULTS"
