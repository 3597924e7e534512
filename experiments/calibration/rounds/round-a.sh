#!/usr/bin/env bash
# Round A: the candidate from experiments/archive/noise (σ 0.3, α_g 0.01) with α_Q/σ² = 0.3, for the
# four §7 variants, paper scale, calibration seeds 1000-1007 (31 min on 2 cores).
set -euo pipefail
target/release/cqlarm sweep --seeds 8 --first-seed 1000 --ablation baseline --ablation six-modules --ablation twelve-composites --ablation noise \
  --set learner.sigma=0.3 --set learner.gating_rate=0.01 --set learner.alpha_q=0.027 --set learner.bias_rate=0.1 --out runs/cal/A --quiet
