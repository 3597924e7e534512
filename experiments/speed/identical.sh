#!/usr/bin/env bash
# Whether two cqlarm binaries train bit-identical learners: small paper-scale sweeps of a few
# ablations (and one with 3 arms a learner) with each, then every metrics.csv and
# checkpoint.bin compared byte for byte, and summary.csv without its wall-time column. For
# a speed change that claims to change no result.
#
#   bash experiments/speed/identical.sh <old cqlarm> <new cqlarm>
set -euo pipefail
OLD="${1:?the old binary}"; NEW="${2:?the new binary}"
OUT="${OUT:-/tmp/cqlarm-identical}"
SMALL=(--seeds 3 --scale paper --cycles-elemental 2 --cycles-composite 2 --set schedule.trials_per_cycle=600 --quiet)
rm -rf "$OUT"; mkdir -p "$OUT"
differ=0
for case in baseline six-modules noise baseline-arms3; do
  abl="${case%-arms3}"; extra=()
  [ "$case" = baseline-arms3 ] && extra=(--set schedule.arms=3)
  "$OLD" sweep "${SMALL[@]}" --ablation "$abl" "${extra[@]}" --out "$OUT/old-$case" >/dev/null
  "$NEW" sweep "${SMALL[@]}" --ablation "$abl" "${extra[@]}" --out "$OUT/new-$case" >/dev/null
  n=0; d=0
  while read -r f; do
    n=$((n + 1))
    cmp -s "$OUT/old-$case/$f" "$OUT/new-$case/$f" || { d=$((d + 1)); echo "differs: $case $f"; }
  done < <(cd "$OUT/old-$case" && find . -name metrics.csv -o -name checkpoint.bin | sort)
  # summary.csv: every column but the last (seconds).
  n=$((n + 1))
  cmp -s <(sed 's/,[^,]*$//' "$OUT/old-$case/summary.csv") <(sed 's/,[^,]*$//' "$OUT/new-$case/summary.csv") || { d=$((d + 1)); echo "differs: $case summary.csv"; }
  echo "$case: $n files compared, $d differ"
  differ=$((differ + d))
done
[ "$differ" -eq 0 ] && echo "identical" || { echo "NOT identical"; exit 1; }
