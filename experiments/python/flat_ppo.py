#!/usr/bin/env python3
"""A flat modern learner on cqlarm's tasks: a cleanrl-style PPO (JAX + optax) through
`cqlarm.ArmVectorEnv`, at a stated budget of env steps, to set beside CQ-L per env step.

The question: does a flat learner, told the task and the augmenting bits (the same 22-value
observation CQ-L's modules and gating get) but given no modules, solve the composites C1 and
C2 that CQ-L decomposes, and at what cost in env steps?

The learner is cleanrl's ppo.py with the changes this arm asks for, each a flag:
- the action is `MultiDiscrete([11, 11])`, one categorical per joint (a factored policy);
- observations are normalised by a running mean and variance (cleanrl's continuous-control
  default; the sensed speeds span ±100 rad/s), frozen for evaluation;
- a truncation (the step limit) bootstraps from the final observation, a termination does not;
- γ, λ, the learning rate, the entropy bonus, the width, the epochs, envs × steps per rollout:
  see `--help` (cleanrl's defaults, 64 tanh units and 4 epochs, do not learn T1 in 3 M steps;
  `run_ppo.sh` has the calibrated settings: 256 units, 10 epochs, γ 0.999).
The reward is the env's own (the paper's), unshaped; `--reward-scale` multiplies it.

Greedy success (the argmax per joint) is measured on `cqlarm eval`'s 500 held-out starts of
the task (`reset(options={"held_out_start": 0})`), the same starts CQ-L's greedy success uses,
`--evals` times a run. A line of JSON per evaluation goes to stdout.

    python experiments/python/flat_ppo.py --task T1 --steps 2000000 --seed 0 > T1-seed0.jsonl

Needs jax and optax, and cqlarm (pip install ./python).
"""
import argparse
import json
import os
import pickle
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax
from gymnasium.vector.vector_env import AutoresetMode

import cqlarm

A = 11  # actions per joint
CHECKPOINT_FORMAT = "flat_ppo checkpoint 1"


def init_params(key, obs_dim, hidden):
    """Actor (two heads of 11 logits) and critic MLPs with tanh, orthogonal init (cleanrl)."""
    def layer(k, m, n, scale):
        return (jax.nn.initializers.orthogonal(scale)(k, (m, n)), jnp.zeros(n))

    ks = jax.random.split(key, 6)
    s2 = float(np.sqrt(2.0))
    actor = [layer(ks[0], obs_dim, hidden, s2), layer(ks[1], hidden, hidden, s2), layer(ks[2], hidden, 2 * A, 0.01)]
    critic = [layer(ks[3], obs_dim, hidden, s2), layer(ks[4], hidden, hidden, s2), layer(ks[5], hidden, 1, 1.0)]
    return {"actor": actor, "critic": critic}


def mlp(layers, x):
    for w, b in layers[:-1]:
        x = jnp.tanh(x @ w + b)
    w, b = layers[-1]
    return x @ w + b


def logits(params, x):
    return mlp(params["actor"], x).reshape(x.shape[0], 2, A)


def value(params, x):
    return mlp(params["critic"], x)[:, 0]


@jax.jit
def sample(params, x, key):
    lg = logits(params, x)
    a = jax.random.categorical(key, lg, axis=-1)
    logp = jnp.take_along_axis(jax.nn.log_softmax(lg), a[..., None], axis=-1)[..., 0].sum(-1)
    return a, logp, value(params, x)


@jax.jit
def greedy(params, x):
    return jnp.argmax(logits(params, x), axis=-1)


class Normaliser:
    """Running mean and variance of observations (parallel Welford, as gymnasium's
    NormalizeObservation), clipped to ±10 after scaling."""

    def __init__(self, dim, enabled=True):
        self.mean, self.var, self.count, self.enabled = np.zeros(dim), np.ones(dim), 1e-4, enabled

    def update(self, x):
        if not self.enabled:
            return
        m, v, n = x.mean(0), x.var(0), x.shape[0]
        delta, total = m - self.mean, self.count + n
        self.mean = self.mean + delta * n / total
        self.var = (self.var * self.count + v * n + delta**2 * self.count * n / total) / total
        self.count = total

    def __call__(self, x):
        if not self.enabled:
            return np.asarray(x, np.float32)
        return np.clip((x - self.mean) / np.sqrt(self.var + 1e-8), -10, 10).astype(np.float32)


def greedy_trials(params, norm, task, starts):
    """The greedy policy on the task's first `starts` held-out starts of `cqlarm eval`: env i runs
    start i once (DISABLED autoreset); finished envs step on, their results not counted. Yields
    (env, live, term, trunc, info) after every step, `live` marking the envs still in their trial
    (the arrays are the env's buffers: read them before the next step)."""
    env = cqlarm.ArmVectorEnv(starts, task=task, autoreset_mode=AutoresetMode.DISABLED, threads=1, copy=False)
    try:
        obs, _ = env.reset(options={"held_out_start": 0})
        done = np.zeros(starts, bool)
        while not done.all():
            a = np.asarray(greedy(params, norm(obs)))
            if done.any():  # so that the batch can step; the new trials are not counted
                env.reset(options={"reset_mask": done.copy()})
            obs, _, term, trunc, info = env.step(a)
            yield env, ~done, term, trunc, info
            done |= term | trunc
    finally:
        env.close()


def scored(params, norm, task, starts):
    """The benchmark's score of the greedy policy (docs/benchmark.md): `cqlarm.evaluate` on the
    same held-out starts, by the package's own loop; it must equal `greedy_success`'s."""
    return cqlarm.evaluate(lambda obs: np.asarray(greedy(params, norm(obs))), task, starts=starts)


def greedy_success(params, norm, task, starts):
    """Greedy success, first-subtask success, collisions and steps a success on `greedy_trials`."""
    success = np.zeros(starts, bool)
    collided = np.zeros(starts, bool)
    stage = np.zeros(starts, int)
    steps = np.zeros(starts, int)
    for _, live, term, _, info in greedy_trials(params, norm, task, starts):
        success |= info["success"] & live
        collided |= term & ~info["success"] & live
        stage = np.where(live, info["stage"], stage)
        steps += live
    return {
        "greedy_success": float(success.mean()),
        "greedy_stage1": float((stage >= 1).mean()),
        "greedy_collisions": float(collided.mean()),  # the rest of the failures are timeouts
        "greedy_steps": float(steps[success].mean()) if success.any() else None,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--task", default="T1", help="the task learnt and measured")
    ap.add_argument("--train-on", metavar="TASKS", help="learn these tasks instead (comma-separated, one drawn "
                    "uniformly at every reset; --task among them), as CQ-L learns its six together; greedy success "
                    "is then measured on each of them (`greedy_by_task`), --task's in the usual keys")
    ap.add_argument("--steps", type=int, default=2_000_000, help="env steps (all envs together)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--rollout", type=int, default=128, help="steps per env per rollout")
    ap.add_argument("--minibatches", type=int, default=4)
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--lam", type=float, default=0.95)
    ap.add_argument("--clip", type=float, default=0.2)
    ap.add_argument("--ent", type=float, default=0.01)
    ap.add_argument("--vf", type=float, default=0.5)
    ap.add_argument("--hidden", type=int, default=64)
    ap.add_argument("--reward-scale", type=float, default=1.0)
    ap.add_argument("--no-norm", action="store_true", help="raw observations")
    ap.add_argument("--evals", type=int, default=10, help="greedy evaluations over the run")
    ap.add_argument("--eval-starts", type=int, default=500)
    ap.add_argument("--checkpoint", metavar="PATH", help="save the run's whole state here every --checkpoint-every "
                    "updates and after each evaluation; if PATH exists, resume from it (its evaluations are printed "
                    "again first, so stdout is always the whole run)")
    ap.add_argument("--checkpoint-every", type=int, default=50, metavar="UPDATES")
    ap.add_argument("--stop-after", type=int, metavar="UPDATES", help="stop (checkpoint saved) after this many "
                    "updates of this invocation")
    args = ap.parse_args()
    if args.stop_after is not None and not args.checkpoint:
        ap.error("--stop-after needs --checkpoint")
    # The settings a checkpoint must agree with to be resumed.
    settings = {k: v for k, v in vars(args).items() if k not in ("checkpoint", "checkpoint_every", "stop_after")}
    if args.train_on is None:  # a run on --task alone keeps the settings of before --train-on: its checkpoints resume
        del settings["train_on"]
    train_on = args.train_on.split(",") if args.train_on else [args.task]
    if args.task not in train_on or len(set(train_on)) != len(train_on):
        ap.error(f"--train-on {args.train_on}: each task once, --task ({args.task}) among them")

    n, T = args.envs, args.rollout
    task = {t: 1.0 for t in train_on} if args.train_on else args.task
    env = cqlarm.ArmVectorEnv(n, task=task, autoreset_mode=AutoresetMode.SAME_STEP, threads=1)
    raw, _ = env.reset(seed=args.seed * 1000)
    norm = Normaliser(raw.shape[1], enabled=not args.no_norm)
    key = jax.random.PRNGKey(args.seed)
    key, k0 = jax.random.split(key)
    params = init_params(k0, raw.shape[1], args.hidden)
    updates_total = args.steps // (n * T)
    schedule = optax.linear_schedule(args.lr, 0.0, updates_total * args.epochs * args.minibatches)
    opt = optax.chain(optax.clip_by_global_norm(0.5), optax.adam(schedule, eps=1e-5))
    opt_state = opt.init(params)

    @jax.jit
    def minibatch(params, opt_state, o, a, logp0, adv, ret):
        def loss(p):
            lg = jax.nn.log_softmax(logits(p, o))
            logp = jnp.take_along_axis(lg, a[..., None], axis=-1)[..., 0].sum(-1)
            ratio = jnp.exp(logp - logp0)
            nadv = (adv - adv.mean()) / (adv.std() + 1e-8)
            pg = jnp.maximum(-nadv * ratio, -nadv * jnp.clip(ratio, 1 - args.clip, 1 + args.clip)).mean()
            v = value(p, o)
            vl = 0.5 * ((v - ret) ** 2).mean()
            ent = -(jnp.exp(lg) * lg).sum(-1).sum(-1).mean()
            return pg + args.vf * vl - args.ent * ent

        g = jax.grad(loss)(params)
        upd, opt_state = opt.update(g, opt_state, params)
        return optax.apply_updates(params, upd), opt_state

    buf_o = np.zeros((T, n, raw.shape[1]), np.float32)
    buf_a = np.zeros((T, n, 2), np.int32)
    buf_logp = np.zeros((T, n), np.float32)
    buf_v = np.zeros((T, n), np.float32)
    buf_r = np.zeros((T, n), np.float32)
    buf_done = np.zeros((T, n), np.float32)
    rng = np.random.default_rng(args.seed)
    # Evaluations after these updates: `--evals` of them, evenly spread, the last at the end.
    eval_at = {round(k * updates_total / args.evals) for k in range(1, args.evals + 1)}
    episodes, successes, stage1 = 0, 0, 0
    lines = []  # the evaluations printed so far
    start, seconds_before = 0, 0.0
    norm.update(raw)
    if args.checkpoint and os.path.exists(args.checkpoint):
        with open(args.checkpoint, "rb") as f:
            ck = pickle.load(f)
        if ck.get("format") != CHECKPOINT_FORMAT or ck["settings"] != settings:
            diff = sorted(k for k in settings if ck.get("settings", {}).get(k) != settings[k])
            raise SystemExit(f"flat_ppo: {args.checkpoint} is a checkpoint of another run (differs in: "
                             f"{', '.join(diff) or 'format'}); remove it or use the same settings")
        start, seconds_before, lines = ck["updates"], ck["seconds"], ck["lines"]
        params = jax.tree_util.tree_map(jnp.asarray, ck["params"])
        opt_state = jax.tree_util.tree_map(jnp.asarray, ck["opt_state"])
        key, rng, env, raw = jnp.asarray(ck["key"]), ck["rng"], ck["env"], ck["raw"]
        norm.mean, norm.var, norm.count = ck["norm"]
        episodes, successes, stage1 = ck["counters"]
        for line in lines:
            print(line, flush=True)

    def save(updates):
        state = {
            "format": CHECKPOINT_FORMAT, "settings": settings, "updates": updates,
            "seconds": seconds_before + time.time() - t0, "lines": lines,
            "params": jax.device_get(params), "opt_state": jax.device_get(opt_state), "key": np.asarray(key),
            "rng": rng, "env": env, "raw": raw, "norm": (norm.mean, norm.var, norm.count),
            "counters": (episodes, successes, stage1),
        }
        with open(args.checkpoint + ".tmp", "wb") as f:
            pickle.dump(state, f)
        os.replace(args.checkpoint + ".tmp", args.checkpoint)

    t0 = time.time()
    for u in range(start, updates_total):
        for t in range(T):
            o = norm(raw)
            key, k = jax.random.split(key)
            a, logp, v = sample(params, o, k)
            a = np.asarray(a)
            raw, r, term, trunc, info = env.step(a)
            r = r * args.reward_scale
            if trunc.any():  # the step limit is not the task's end: bootstrap from the final observation
                fin = norm(info["final_obs"][trunc])
                r = r.copy()
                r[trunc] += args.gamma * np.asarray(value(params, fin))
            buf_o[t], buf_a[t], buf_logp[t], buf_v[t], buf_r[t] = o, a, np.asarray(logp), np.asarray(v), r
            done = term | trunc
            buf_done[t] = done
            norm.update(raw)
            if done.any():
                fi = info["final_info"]
                episodes += int(done.sum())
                successes += int(fi["success"][done].sum())
                stage1 += int((fi["stage"][done] >= 1).sum())
        # GAE(λ); a done at t cuts the trace between t and t + 1.
        next_v = np.asarray(value(params, norm(raw)))
        adv = np.zeros((T, n), np.float32)
        last = np.zeros(n, np.float32)
        for t in reversed(range(T)):
            nv = next_v if t == T - 1 else buf_v[t + 1]
            nonterminal = 1.0 - buf_done[t]
            delta = buf_r[t] + args.gamma * nv * nonterminal - buf_v[t]
            last = delta + args.gamma * args.lam * nonterminal * last
            adv[t] = last
        ret = adv + buf_v
        flat = lambda x: x.reshape((T * n,) + x.shape[2:])
        fo, fa, fl, fadv, fret = map(flat, (buf_o, buf_a, buf_logp, adv, ret))
        mb = T * n // args.minibatches
        for _ in range(args.epochs):
            perm = rng.permutation(T * n)
            for i in range(args.minibatches):
                j = perm[i * mb:(i + 1) * mb]
                params, opt_state = minibatch(params, opt_state, fo[j], fa[j], fl[j], fadv[j], fret[j])
        evaluated = u + 1 in eval_at
        if evaluated:
            greedy = {t: greedy_success(params, norm, t, args.eval_starts) for t in train_on}
            by_task = {"greedy_by_task": {t: g["greedy_success"] for t, g in greedy.items()}} if args.train_on else {}
            evaluate = scored(params, norm, args.task, args.eval_starts)
            assert evaluate == greedy[args.task]["greedy_success"], (evaluate, greedy[args.task])
            lines.append(json.dumps({
                "learner": "ppo", "task": args.task, "seed": args.seed, "env_steps": (u + 1) * n * T,
                "train_success": round(successes / max(episodes, 1), 4), "train_stage1": round(stage1 / max(episodes, 1), 4),
                "episodes": episodes, **greedy[args.task], "evaluate": evaluate, **by_task,
                "seconds": round(seconds_before + time.time() - t0, 1),
            }))
            print(lines[-1], flush=True)
            episodes, successes, stage1 = 0, 0, 0
        stop = args.stop_after is not None and u + 1 - start >= args.stop_after
        if args.checkpoint and (evaluated or stop or (u + 1) % args.checkpoint_every == 0):
            save(u + 1)
        if stop:
            return


if __name__ == "__main__":
    main()
