#!/usr/bin/env python3
"""A flat modern learner on cqlarm's tasks: a cleanrl-style DQN (JAX + optax) on T1 and C1,
through `cqlarm.ArmVectorEnv`, at a stated budget of env steps, beside CQ-L.

The question: does a flat learner, told the task and the augmenting bits (the same
observation CQ-L's modules and gating get, as a 22-value vector) but given no modules,
solve the composite C1 that CQ-L decomposes within 3 cycles of seeing it?

DQN over the 121 joint actions (11 per joint), an MLP 22-256-256-121, Adam 2.5e-4, γ 0.99
(the paper's γ is 1; DQN needs a discount), ε from 1 to 0.05 over the first half, a replay of
200k transitions, a batch of 256, an update every 4 vector steps of 16 envs, the target
copied every 1,000 updates, SAME_STEP autoreset (the final observation bootstraps a
truncation and not a termination). Greedy success is measured on 500 held-out start states
(seeds 10⁶ + i, the same for every run), with the fraction of trials that completed at least
the first subtask (`stage1`: for C1, reached D1).

    python experiments/python/flat_dqn.py --task C1 --steps 4000000 --seed 0 > out.jsonl

Needs jax and optax (experiments/peers' venv has both) and cqlarm (pip install ./python).
"""
import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax
from gymnasium.vector.vector_env import AutoresetMode

import cqlarm

A = 11


def init_mlp(key, sizes):
    params = []
    for k, (m, n) in zip(jax.random.split(key, len(sizes) - 1), zip(sizes[:-1], sizes[1:])):
        w = jax.random.normal(k, (m, n)) * jnp.sqrt(2.0 / m)
        params.append((w, jnp.zeros(n)))
    return params


def q_values(params, x):
    for w, b in params[:-1]:
        x = jax.nn.relu(x @ w + b)
    w, b = params[-1]
    return x @ w + b


def greedy_success(params, task, starts=500):
    """Greedy success on `starts` held-out start states (DISABLED autoreset: each env one trial)."""
    env = cqlarm.ArmVectorEnv(starts, task=task, autoreset_mode=AutoresetMode.DISABLED)
    obs, _ = env.reset(seed=1_000_000)
    done = np.zeros(starts, bool)
    success = np.zeros(starts, bool)
    stage = np.zeros(starts, int)
    qf = jax.jit(q_values)
    while not done.all():
        a = np.asarray(jnp.argmax(qf(params, jnp.asarray(obs)), axis=1))
        acts = np.stack([a // A, a % A], axis=1)
        # Finished envs are reset (their new trials are not counted) so the batch can step.
        if done.any():
            env.reset(options={"reset_mask": done.copy()})
        obs, _, term, trunc, info = env.step(acts)
        obs = obs.copy()
        success |= info["success"] & ~done
        stage = np.where(done, stage, info["stage"])
        done |= term | trunc
    return float(success.mean()), float((stage >= 1).mean())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="C1")
    ap.add_argument("--steps", type=int, default=4_000_000, help="env steps (all envs together)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--envs", type=int, default=16)
    ap.add_argument("--evals", type=int, default=8, help="greedy evaluations over the run")
    args = ap.parse_args()

    n = args.envs
    env = cqlarm.ArmVectorEnv(n, task=args.task, autoreset_mode=AutoresetMode.SAME_STEP, threads=1)
    obs, _ = env.reset(seed=args.seed * 1000)
    obs = obs.copy()
    key = jax.random.PRNGKey(args.seed)
    params = init_mlp(key, [cqlarm._cqlarm.OBS, 256, 256, A * A])
    target = params
    opt = optax.adam(2.5e-4)
    opt_state = opt.init(params)
    gamma = 0.99

    @jax.jit
    def update(params, target, opt_state, o, a, r, o2, d):
        q_next = jnp.max(q_values(target, o2), axis=1)
        y = r + gamma * q_next * (1.0 - d)

        def loss(p):
            q = jnp.take_along_axis(q_values(p, o), a[:, None], axis=1)[:, 0]
            return jnp.mean((q - y) ** 2)

        l, g = jax.value_and_grad(loss)(params)
        updates, opt_state = opt.update(g, opt_state)
        return optax.apply_updates(params, updates), opt_state, l

    act = jax.jit(lambda p, o: jnp.argmax(q_values(p, o), axis=1))
    size = 200_000
    buf_o = np.zeros((size, obs.shape[1]), np.float32)
    buf_o2 = np.zeros_like(buf_o)
    buf_a = np.zeros(size, np.int32)
    buf_r = np.zeros(size, np.float32)
    buf_d = np.zeros(size, np.float32)
    ptr, full = 0, False
    rng = np.random.default_rng(args.seed)
    vsteps = args.steps // n
    eval_every = max(1, vsteps // args.evals)
    updates = 0
    t0 = time.time()
    episodes, successes, stage1 = 0, 0, 0
    for t in range(vsteps):
        eps = max(0.05, 1.0 - (1.0 - 0.05) * t / (0.5 * vsteps))
        a = np.array(act(params, jnp.asarray(obs)))
        explore = rng.random(n) < eps
        a[explore] = rng.integers(0, A * A, explore.sum())
        nxt, r, term, trunc, info = env.step(np.stack([a // A, a % A], axis=1))
        done = term | trunc
        real_next = nxt.copy()
        real_next[done] = info["final_obs"][done]
        idx = (ptr + np.arange(n)) % size
        buf_o[idx], buf_o2[idx], buf_a[idx], buf_r[idx], buf_d[idx] = obs, real_next, a, r, term.astype(np.float32)
        ptr = (ptr + n) % size
        full |= ptr < n
        episodes += int(done.sum())
        successes += int(info["final_info"]["success"][done].sum())
        stage1 += int((info["final_info"]["stage"][done] >= 1).sum())
        obs = nxt.copy()
        stored = size if full else ptr
        if stored >= 10_000 and t % 4 == 0:
            j = rng.integers(0, stored, 256)
            params, opt_state, loss = update(params, target, opt_state, buf_o[j], buf_a[j], buf_r[j], buf_o2[j], buf_d[j])
            updates += 1
            if updates % 1000 == 0:
                target = params
        if (t + 1) % eval_every == 0 or t + 1 == vsteps:
            greedy, greedy_stage1 = greedy_success(params, args.task)
            print(json.dumps({
                "task": args.task, "seed": args.seed, "env_steps": (t + 1) * n, "epsilon": round(eps, 3),
                "train_success": round(successes / max(episodes, 1), 4), "episodes": episodes,
                "train_stage1": round(stage1 / max(episodes, 1), 4),
                "greedy_success": greedy, "greedy_stage1": greedy_stage1, "seconds": round(time.time() - t0, 1),
            }), flush=True)
            episodes, successes, stage1 = 0, 0, 0


if __name__ == "__main__":
    main()
