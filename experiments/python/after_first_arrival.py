#!/usr/bin/env python3
"""How a flat PPO's greedy trials of a composite end after its first arrival, from a checkpoint.

    python experiments/python/after_first_arrival.py CHECKPOINT [--starts 500]

CHECKPOINT is a `flat_ppo.py --checkpoint` file (a run stopped with `--stop-after U` gives the
policy after U updates, bit-identical to the unbroken run's). Its greedy policy runs `cqlarm
eval`'s held-out starts of the run's task once each, as `flat_ppo.py`'s evaluation does; for
the trials that reached the first destination it prints how many steps they went on, how
they ended (`cqlarm.EVENTS`), and whether at a joint limit (the run's world's allowed
ranges) or on an obstacle.
"""
import argparse
import pickle
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import cqlarm

sys.path.insert(0, str(Path(__file__).resolve().parent))
import flat_ppo  # noqa: E402

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--starts", type=int, default=500)
    args = ap.parse_args()
    with open(args.checkpoint, "rb") as f:
        ck = pickle.load(f)
    if ck.get("format") != flat_ppo.CHECKPOINT_FORMAT:
        raise SystemExit(f"after_first_arrival: {args.checkpoint} is not a flat_ppo.py checkpoint")
    task, n = ck["settings"]["task"], args.starts
    params = jax.tree_util.tree_map(jnp.asarray, ck["params"])
    norm = flat_ppo.Normaliser(len(ck["norm"][0]))
    norm.mean, norm.var, norm.count = ck["norm"]
    world = ck["env"].experiment["world"]  # the run's own (the training env travels in the checkpoint)

    success = np.zeros(n, bool)
    steps, arrived_at = np.zeros(n, int), np.full(n, -1)
    event, state = np.zeros(n, int), np.zeros((n, 4))
    for env, live, term, trunc, info in flat_ppo.greedy_trials(params, norm, task, n):
        steps += live
        first = live & (info["stage"] >= 1) & (arrived_at < 0)
        arrived_at[first] = steps[first]
        end = live & (term | trunc)
        event[end], state[end] = info["event"][end], env.states()[end]
        success |= info["success"] & live

    reached = arrived_at >= 0
    after = steps[reached] - arrived_at[reached]
    th1, th2 = state[reached, 0], state[reached, 2]
    (lo1, hi1), (lo2, hi2) = world["theta1_range"], world["theta2_range"]
    at_limit = (th1 <= lo1 + 1e-3) | (th1 >= hi1 - 1e-3) | (th2 <= lo2 + 1e-3) | (th2 >= hi2 - 1e-3)
    ends = {cqlarm.EVENTS.get(int(e), str(e)): int((event[reached] == e).sum()) for e in np.unique(event[reached])}
    print(f"{task}, after {ck['updates']} updates: greedy success {success.mean():.3f}, first destination reached "
          f"{reached.mean():.3f} ({reached.sum()} of {n} starts)")
    if reached.any():
        print(f"steps after the first arrival: mean {after.mean():.2f}, median {np.median(after):.0f}, "
              f"range {after.min()}-{after.max()}")
        print(f"how they ended: {ends}; at a joint limit: {at_limit.sum()} of {reached.sum()}")
        print(f"|θ̇1|, |θ̇2| at the end (mean, rad/s): {np.abs(state[reached, 1]).mean():.2f}, "
              f"{np.abs(state[reached, 3]).mean():.2f}")


if __name__ == "__main__":
    main()
