#!/usr/bin/env bash
# The quick scale's shared parameter set: every setting is trained on the calibration seeds
# 1000-1003 for the four §7 variants at once (one sweep each), σ = 0.3 throughout.
#   bash experiments/calibration/rounds/quick_grid.sh runs/cal/quick
set -euo pipefail
OUT=${1:-runs/cal/quick}
BIN=${BIN:-target/release/cqlarm}
mkdir -p "$OUT"
for aq in 0.027 0.045 0.063; do        # α_Q/σ² = 0.3, 0.5, 0.7 at σ = 0.3
  for ag in 0.02 0.05; do
    for ab in 0.1 0.02; do
      d="$OUT/aq$aq-ag$ag-ab$ab"
      [ -f "$d/summary.csv" ] && continue
      rm -rf "$d"
      $BIN sweep --seeds 4 --first-seed 1000 --scale quick --ablation baseline --ablation six-modules --ablation twelve-composites --ablation noise \
        --set learner.sigma=0.3 --set learner.alpha_q=$aq --set learner.gating_rate=$ag --set learner.bias_rate=$ab --out "$d" --quiet > /dev/null 2>&1
      echo "$d done"
    done
  done
done
