"""Reference values for the suite aggregates (`cqlarm::stats::aggregate`, checked by
tests/it/stats.rs): rliable 1.2.0's IQM, probability of improvement and stratified
bootstrap intervals on fixed score matrices, with the bootstrap's draws written out so that
the Rust intervals can be computed from the very same resamples.

    pip install rliable==1.2.0 "pandas<3"     # arch 7.2 (rliable's bootstrap) fails under pandas 3
    python3 experiments/stats_reference/aggregate.py > experiments/stats_reference/aggregate.json

rliable's `StratifiedBootstrap` draws its indices from numpy's global legacy generator
(`np.random.choice(runs, (runs, tasks))` once a resample, one matrix after another for the
independent bootstrap of two learners); the script seeds it, lets rliable compute its
intervals, draws the same indices again, and checks that they give rliable's intervals
before it writes them.
"""

import json
import sys

import arch
import numpy as np
import rliable
import scipy
from rliable import library as rly
from rliable import metrics

RUNS_X, RUNS_Y, TASKS, REPS, SEED = 16, 12, 12, 100, 20261225


def scores(rng, runs, skill):
    """Success rates of `runs` seeds on `TASKS` tasks, k/500 as eval's, with ties."""
    p = np.clip(rng.normal(skill, 0.25, size=(runs, TASKS)), 0.0, 1.0)
    return np.round(p * 500) / 500


rng = np.random.default_rng(7)
x, y = scores(rng, RUNS_X, 0.7), scores(rng, RUNS_Y, 0.55)
y[:, 0] = x[:RUNS_Y, 0]  # a task with many equal values across the learners
x[:, 1] = 1.0  # and one where a learner always succeeds


def iqm(m):
    return np.array([metrics.aggregate_iqm(m)])


def poi(a, b):
    return np.array([metrics.probability_of_improvement(a, b)])


np.random.seed(SEED)
iqm_point, iqm_ci = rly.get_interval_estimates({"x": x}, iqm, reps=REPS)
np.random.seed(SEED + 1)
poi_point, poi_ci = rly.get_interval_estimates({"xy": [x, y]}, poi, reps=REPS)

# The same draws again, and the intervals they give.
np.random.seed(SEED)
iqm_draws = [np.random.choice(RUNS_X, (RUNS_X, TASKS), replace=True) for _ in range(REPS)]
np.random.seed(SEED + 1)
poi_draws = [
    (np.random.choice(RUNS_X, (RUNS_X, TASKS), replace=True), np.random.choice(RUNS_Y, (RUNS_Y, TASKS), replace=True))
    for _ in range(REPS)
]
cols_x, cols_y = np.arange(TASKS)[None, :], np.arange(TASKS)[None, :]
iqm_stats = [metrics.aggregate_iqm(x[d, cols_x]) for d in iqm_draws]
poi_stats = [metrics.probability_of_improvement(x[dx, cols_x], y[dy, cols_y]) for dx, dy in poi_draws]
again_iqm = np.percentile(iqm_stats, [2.5, 97.5])
again_poi = np.percentile(poi_stats, [2.5, 97.5])
assert np.array_equal(again_iqm, iqm_ci["x"][:, 0]), (again_iqm, iqm_ci)
assert np.array_equal(again_poi, poi_ci["xy"][:, 0]), (again_poi, poi_ci)

json.dump(
    {
        "produced_by": "experiments/stats_reference/aggregate.py",
        "versions": {
            "rliable": rliable.__version__ if hasattr(rliable, "__version__") else "1.2.0",
            "arch": arch.__version__,
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "python": sys.version.split()[0],
        },
        "x": x.tolist(),
        "y": y.tolist(),
        "iqm_x": float(metrics.aggregate_iqm(x)),
        "iqm_y": float(metrics.aggregate_iqm(y)),
        "poi_xy": float(metrics.probability_of_improvement(x, y)),
        "poi_yx": float(metrics.probability_of_improvement(y, x)),
        "level": 0.95,
        "iqm_x_ci": [float(v) for v in iqm_ci["x"][:, 0]],
        "poi_xy_ci": [float(v) for v in poi_ci["xy"][:, 0]],
        "iqm_draws": [d.tolist() for d in iqm_draws],
        "poi_draws": [[dx.tolist(), dy.tolist()] for dx, dy in poi_draws],
    },
    sys.stdout,
    separators=(",", ":"),
)
print()
