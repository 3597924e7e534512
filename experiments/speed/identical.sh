#!/usr/bin/env bash
# Whether two cqlarm binaries train bit-identical learners: small paper-scale sweeps of every
# preset (and the baseline with 3 arms a learner) with each, then every metrics.csv column and
# checkpoint.bin field and weight compared (same.py), and summary.csv without its wall-time column. For
# a speed change that claims to change no result. The old binary runs with the new one's parameter
# set where their defaults differ (pin.py prints the --set arguments it adds).
#
#   bash experiments/speed/identical.sh <old cqlarm> <new cqlarm>
set -euo pipefail
OLD="${1:?the old binary}"; NEW="${2:?the new binary}"
OUT="${OUT:-/tmp/cqlarm-identical}"
SMALL=(--seeds 3 --scale paper --cycles-elemental 2 --cycles-composite 2 --set schedule.trials_per_cycle=600 --quiet)
rm -rf "$OUT"; mkdir -p "$OUT"
mapfile -t pin < <(python3 "$(dirname "$0")/pin.py" "$OLD" "$NEW" "$OUT")
[ "${#pin[@]}" -eq 0 ] || echo "the old binary runs with: ${pin[*]}"
differ=0
for case in baseline six-modules twelve-composites noise singh-rules all-tasks monolithic baseline-arms3; do
  abl="${case%-arms3}"; extra=()
  [ "$case" = baseline-arms3 ] && extra=(--set schedule.arms=3)
  "$OLD" sweep "${SMALL[@]}" --ablation "$abl" "${extra[@]}" "${pin[@]}" --out "$OUT/old-$case" >/dev/null
  "$NEW" sweep "${SMALL[@]}" --ablation "$abl" "${extra[@]}" --out "$OUT/new-$case" >/dev/null
  # Every file and column the old binary writes, byte for byte (same.py); a column or
  # field that only the new one writes is listed, not compared.
  n=0; d=0
  if ! python3 "$(dirname "$0")/same.py" "$OUT/old-$case" "$OUT/new-$case"; then d=$((d + 1)); fi
  # summary.csv: every column but the last (seconds).
  n=$((n + 1))
  cmp -s <(sed 's/,[^,]*$//' "$OUT/old-$case/summary.csv") <(sed 's/,[^,]*$//' "$OUT/new-$case/summary.csv") || { d=$((d + 1)); echo "differs: $case summary.csv"; }
  echo "$case: $d differ"
  differ=$((differ + d))
done
[ "$differ" -eq 0 ] && echo "identical" || { echo "NOT identical"; exit 1; }
