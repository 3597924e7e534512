#!/usr/bin/env python3
"""The fidelity search: one learner parameter set for every preset, chosen by its distance to
the paper's *timings*, under the constraint that every outcome claim still holds.

    python3 experiments/calibration/search/search.py run  [--trials N]   # start or continue
    python3 experiments/calibration/search/search.py best [--top 10]     # the best candidates
    python3 experiments/calibration/search/search.py plot                # the trade-off figure
    python3 experiments/calibration/search/search.py confirm --trial N   # the default's rule, on 16 seeds

The study is optuna's (TPE, multivariate, constrained) in a SQLite file beside this script
(`study.db`), so a search that is killed continues where it stopped: a trial whose worker
died is marked failed by its stale heartbeat and retried with the same parameters, and its
sweep continues from its checkpoints (`cqlarm sweep --resume`). Several workers (a Slurm
array, `slurm.sh`) can share the study.

Each candidate is one `cqlarm sweep --plan experiments/calibration/search/candidate.toml --set ...`
(the records' four presets and Singh's rules) over the
calibration seeds 1000.. (never the reported 0-31), judged by `cqlarm report`: the timings
are the claims table's own numbers (`data/claims.csv`), the outcome constraints the per-seed
table's. While it runs, the driver reads the baseline's `metrics.csv` at every checkpoint
and reports an estimate of claim 1's distance (the divergence cycle so far, by the same
definition as `measures::divergence`) to optuna's pruner, which stops candidates whose gating
has clearly decided too early or not at all.

Nothing here learns or simulates: the Rust binary does all of that; this file only chooses
parameters, reads the results and scores them against the paper's text.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import resource
import shutil
import signal
import statistics
import subprocess
import sys
import time
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
# A candidate's plan: the records' four presets and, since study fidelity-3, Singh's rules.
PLAN = HERE / "candidate.toml"
STORAGE = f"sqlite:///{HERE / 'study.db'}"
# The study. "fidelity" (trials 0-11, 2026-12-18) scored Figure 4's dip against the running
# peak and searched α_b/α_g in 0.05-0.5; "fidelity-2" holds its trials re-scored from their
# reports (`rescore`) and goes on from there. "fidelity-3" adds claim 8 (Singh's rules fail on
# the composites) as a constraint: its candidates run `singh-rules` too (candidate.toml), and
# `rescore --from fidelity-2 --complete` ran it for the older complete trials. "fidelity-4"
# searches the selection rule of the stochastic switch too (`learner.selection`: step or
# stage), a wider β range, and runs Singh's setting (`singh-all-tasks`, claim 8b); claim 8
# is the share of seeds that solve C1-C3, as the report judges it.
STUDY = "fidelity-4"

# The paper's windows (its §7 text, cycles of its 200 + 100 schedule) and the Fig. 4 rule.
CLAIM1 = (50.0, 75.0)  # elemental gating diverges "between cycles 50 and 75"
CLAIM2 = (0.0, 25.0)  # composite gating diverges within cycles 200-225 (cycles into phase 2)
CLAIM3 = (15.0, 35.0)  # recovery "in the next 25 cycles": about 25, judged in 15-35
HALF = (0.4, 0.6)  # successes fall "to about half"
DIP = 0.10  # Fig. 4: phase 1's median successes curve drops no deeper than 10 % of its peak
MARGIN = 1.0  # measures::MARGIN
PHASE1 = 200

# Outcome constraints (fractions of seeds), the issue's: baseline >= 97 %, the others >= 90 %.
BASE_DECOMPOSED = 0.97
OTHERS = 0.90
# Claims 8 and 8b, the report's rule: Singh's rules solve C1-C3 (decomposed, greedy >= 0.8) on
# a share of seeds at least this far below the baseline's.
COMPARISON_GAP = 0.3
# The confirmation of a candidate (the rule that chooses the default): every row of the
# claims table but 3b reproduced on these calibration seeds, with the records' plans.
CONFIRM_SEEDS = (1004, 16)
RECORD_PLANS = {"paper": ROOT / "experiments/records/paper.toml", "comparisons": ROOT / "experiments/records/comparisons.toml"}

# Pruning: an estimate of claim 1's distance (in window half-widths of 25 cycles) above this,
# at a checkpoint from cycle 30 on, stops the candidate: a median divergence before cycle 25 (seen from cycle 30) or after cycle 100 (seen at cycle 100).
PRUNE_ABOVE = 1.0
PRUNE_FROM = 30


# The open parameters of SPEC §4 and their ranges: (low, high, log scale). α_Q/σ² rather than
# α_Q, α_b/α_g rather than α_b: the calibration rounds found those ratios to be what matters.
# The bias ratio reaches 50 since study fidelity-2: the per-ablation set of 2026-12-13
# (α_g 0.002, α_b 0.1: a ratio of 50) recovered in ≈ 23 cycles, the paper's timing, and the
# first study's 0.05–0.5 could not reach it.
# β's range is wider since study fidelity-4: a shorter ramp moved one seed's divergence from
# >= 50 to 39 at the same α_g, and fidelity-3's β_start stopped at 40.
SPACE = {
    "sigma": (0.15, 0.5, False),
    "q_step": (0.1, 0.8, True),  # α_Q / σ²
    "gating_rate": (0.001, 0.03, True),
    "bias_ratio": (0.05, 50.0, True),  # α_b / α_g
    "beta_start": (5.0, 100.0, True),
    "beta_end": (100.0, 800.0, True),
    "init_weight": (0.001, 0.05, True),
}
# The selection rule of the stochastic switch (SPEC §4, step 1): a free choice of the paper's
# text, searched as a categorical parameter.
SELECTION = ("step", "stage")


def distributions():
    import optuna

    d = {n: optuna.distributions.FloatDistribution(lo, hi, log=log) for n, (lo, hi, log) in SPACE.items()}
    d["selection"] = optuna.distributions.CategoricalDistribution(SELECTION)
    return d


def sets_of(p: dict) -> dict:
    """The `--set` values of a point of the space (a point without a selection: `step`)."""
    return {
        "learner.sigma": p["sigma"],
        "learner.alpha_q": p["q_step"] * p["sigma"] * p["sigma"],
        "learner.gating_rate": p["gating_rate"],
        "learner.bias_rate": p["bias_ratio"] * p["gating_rate"],
        "learner.beta_start": p["beta_start"],
        "learner.beta_end": p["beta_end"],
        "learner.init_weight": p["init_weight"],
        "learner.selection": p.get("selection", "step"),
    }


def space(trial):
    point = {n: trial.suggest_float(n, lo, hi, log=log) for n, (lo, hi, log) in SPACE.items()}
    point["selection"] = trial.suggest_categorical("selection", SELECTION)
    return sets_of(point)


def set_arg(k: str, v) -> str:
    """`--set` text: a number as Python writes it, a word as a TOML string."""
    return f"{k}={v!r}" if isinstance(v, (int, float)) else f'{k}="{v}"'


# Points the calibration rounds already knew (experiments/calibration/rounds/), given to TPE
# first: the shared set of the records, round C's slower setting, and two slower still.
KNOWN = [
    dict(sigma=0.3, q_step=0.3, gating_rate=0.03, bias_ratio=0.005 / 0.03, beta_start=20.0, beta_end=200.0, init_weight=0.01, selection="step"),
    dict(sigma=0.3, q_step=0.3, gating_rate=0.0035, bias_ratio=0.4, beta_start=20.0, beta_end=200.0, init_weight=0.01, selection="step"),
    dict(sigma=0.3, q_step=0.3, gating_rate=0.0035, bias_ratio=0.4, beta_start=20.0, beta_end=200.0, init_weight=0.01, selection="stage"),
    dict(sigma=0.3, q_step=0.3, gating_rate=0.03, bias_ratio=0.005 / 0.03, beta_start=20.0, beta_end=200.0, init_weight=0.01, selection="stage"),
]


def window_distance(value: float, window: tuple[float, float], scale: float) -> float:
    """0 inside the window, else the distance to it in units of `scale`; a small pull towards
    the window's centre breaks ties between candidates that are all inside."""
    if not math.isfinite(value):
        return 4.0
    lo, hi = window
    outside = max(lo - value, 0.0, value - hi) / scale
    centre = abs(value - (lo + hi) / 2) / ((hi - lo) / 2)
    return outside + 0.05 * min(centre, 4.0)


# --- reading what cqlarm wrote ----------------------------------------------------------


def read_metrics(path: Path) -> dict[str, list[float]]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    return {k: [float(r[k]) if r[k] not in ("", "NaN", "nan") else math.nan for r in rows] for k in rows[0]}


def provisional_divergence(cols: dict[str, list[float]], task: str, modules: int) -> float | None:
    """measures::divergence over the cycles written so far: the first cycle from which the
    current leader leads every other module by >= MARGIN through the last cycle written."""
    rows = [cols.get(f"s_{task}_000_m{m}") for m in range(1, modules + 1)]
    if any(r is None for r in rows) or not rows[0]:
        return None
    n = len(rows[0])

    def lead(c):
        v = [r[c] for r in rows]
        if any(not math.isfinite(x) for x in v):
            return None
        best = max(range(len(v)), key=lambda i: (v[i], -i))
        second = max((x for i, x in enumerate(v) if i != best), default=-math.inf)
        return best, v[best] - second

    last = lead(n - 1)
    if last is None or last[1] < MARGIN:
        return None
    first = n - 1
    while first > 0:
        prev = lead(first - 1)
        if prev is None or prev[0] != last[0] or prev[1] < MARGIN:
            break
        first -= 1
    return cols["cycle"][first]


def claim1_estimate(sweep: Path, seeds: list[int]) -> tuple[int, float] | None:
    """(cycles written by every baseline seed, estimated claim-1 distance): the median over
    seeds of the last elemental task's provisional divergence, a seed not yet diverged
    counted at the next cycle (a lower bound on its final cycle)."""
    per_seed, done = [], []
    for s in seeds:
        p = sweep / "baseline" / f"seed-{s}" / "metrics.csv"
        if not p.exists():
            return None
        cols = read_metrics(p)
        if not cols:
            return None
        n = int(cols["cycle"][-1])
        done.append(n)
        cycles = [provisional_divergence(cols, t, 3) for t in ("T1", "T2", "T3")]
        per_seed.append(n + 1 if any(c is None for c in cycles) else max(cycles))
    return min(done), window_distance(statistics.median(per_seed), CLAIM1, 25.0)


def per_seed_table(report: Path) -> dict[str, dict[int, dict[str, float]]]:
    out: dict[str, dict[int, dict[str, float]]] = {}
    with open(report / "data" / "per_seed.csv", newline="") as f:
        for r in csv.DictReader(f):
            v = float(r["value"]) if r["value"] not in ("", "NaN", "nan") else math.nan
            out.setdefault(r["variant"], {}).setdefault(int(r["seed"]), {})[r["measure"]] = v
    return out


def claims_of(report: Path) -> dict[str, dict]:
    """The report's claims table as data (`data/claims.csv`): per claim, its verdict and its
    numbers keyed (variant, measure)."""
    out: dict[str, dict] = {}
    with open(report / "data" / "claims.csv", newline="") as f:
        for r in csv.DictReader(f):
            c = out.setdefault(r["claim"], {"verdict": r["verdict"], "values": {}})
            if r["measure"]:
                c["values"][(r["variant"], r["measure"])] = float(r["value"]) if r["value"] else math.nan
    return out


def ensure_claims(report: Path, binary: Path):
    """A report written before the claims were data gets them: `variants.csv` from its sweeps'
    manifests (where missing), then `cqlarm report --judge`."""
    if (report / "data" / "claims.csv").exists():
        return
    variants = report / "data" / "variants.csv"
    if not variants.exists():
        rows = {}
        for m in report.parent.parent.glob(f"{report.parent.name}*/manifest.json"):
            for e in json.loads(m.read_text())["plan"]["experiments"]:
                rows[e["variant"]] = f"{e['variant']},{e['preset']},{e['schedule']['cycles_elemental']},{e['schedule']['cycles_composite']}"
        variants.write_text("variant,preset,cycles_elemental,cycles_composite\n" + "".join(v + "\n" for v in rows.values()))
    subprocess.run([str(binary), "report", "--judge", str(report)], check=True, stdout=subprocess.DEVNULL)


def median(values):
    v = [x for x in values if math.isfinite(x)]
    return statistics.median(v) if v else math.nan


def measures(report: Path) -> dict[str, float]:
    """Every number the objective and the constraints use, from the report's per-seed table."""
    t = per_seed_table(report)
    base, six, noise, twelve, singh = (t.get(k, {}) for k in ("baseline", "six-modules", "noise", "twelve-composites", "singh-rules"))

    def decomposed(row, names):
        return all(row.get(f"decomposed_{c}", 0.0) == 1.0 for c in names)

    paper3 = ("C1", "C2", "C3")
    claims = claims_of(report)
    value = lambda claim, measure, variant="baseline": claims.get(claim, {}).get("values", {}).get((variant, measure), math.nan)  # noqa: E731
    solved = lambda claim, variant: value(claim, "solved_share", variant)  # noqa: E731
    twelve_names = sorted({k[len("decomposed_") :] for r in twelve.values() for k in r if k.startswith("decomposed_") and not k.startswith("decomposed_at")})
    frac = lambda xs: sum(xs) / len(xs) if xs else 0.0  # noqa: E731
    recovery = value("3b", "recovery_median")
    m = {
        # The timings: the claims table's own numbers.
        "claim1_divergence": value("1", "divergence_median"),
        "claim1_diverged": value("1", "diverged_share"),
        "claim2_composite_divergence": value("2", "stage_divergence_median"),
        "claim3_recovery": recovery if math.isfinite(recovery) else 100.0,
        "claim3_recovered": value("3", "recovered_share"),
        "claim3_drop_ratio": value("3", "drop_ratio_median"),
        "fig4_dip": value("10", "phase1_dip"),
        # The outcomes: fractions of seeds, from the per-seed table.
        "base_decomposed": frac([decomposed(r, paper3) for r in base.values()]),
        "six_three_used": frac([r.get("modules_used") == 3.0 for r in six.values()]),
        "twelve_all": frac([decomposed(r, twelve_names) for r in twelve.values()]) if twelve_names else 0.0,
        "noise_decomposed": frac([decomposed(r, paper3) for r in noise.values()]),
        "noise_success_300": median([r.get("success_at_300", math.nan) for r in noise.values()]),
        "base_success_300": median([r.get("success_at_300", math.nan) for r in base.values()]),
        "noise_success_200": median([r.get("success_at_200", math.nan) for r in noise.values()]),
        "base_success_200": median([r.get("success_at_200", math.nan) for r in base.values()]),
        "base_greedy_C": median([statistics.mean(r.get(f"greedy_{c}", 0.0) for c in paper3) for r in base.values()]),
        "six_greedy_C": median([statistics.mean(r.get(f"greedy_{c}", 0.0) for c in paper3) for r in six.values()]),
        "singh_greedy_C": median([statistics.mean(r.get(f"greedy_{c}", 0.0) for c in paper3) for r in singh.values()]),
        "singh_decomposed": frac([decomposed(r, paper3) for r in singh.values()]) if singh else math.nan,
        # Claims 8 and 8b: the shares of seeds that solve C1-C3 (NaN without the runs).
        "base_solved": solved("8", "baseline"),
        "singh_solved": solved("8", "singh-rules"),
        "singh_all_solved": solved("8b", "singh-all-tasks"),
    }
    return m


def objective_of(m: dict[str, float]) -> float:
    """The distance to the paper's timings, in window half-widths (0: every timing inside)."""
    return (
        window_distance(m["claim1_divergence"], CLAIM1, 25.0)
        + window_distance(m["claim2_composite_divergence"], CLAIM2, 25.0)
        + window_distance(m["claim3_recovery"], CLAIM3, 10.0)
        + window_distance(m["claim3_drop_ratio"], HALF, 0.1)
        + max(m["fig4_dip"] - DIP, 0.0) / DIP
    )


def constraints_of(m: dict[str, float]) -> list[float]:
    """Each <= 0 when the outcome claim holds (optuna's convention)."""
    lower = lambda a, b: (a - b) if math.isfinite(a) and math.isfinite(b) else 1.0  # noqa: E731
    return [
        BASE_DECOMPOSED - m["base_decomposed"],
        OTHERS - m["six_three_used"],
        OTHERS - m["twelve_all"],
        OTHERS - m["noise_decomposed"],
        max(lower(m["noise_success_200"], m["base_success_200"]), lower(m["noise_success_300"], m["base_success_300"])),
        # Claims 8 and 8b; unknown (no runs) counts as violated: not known to be feasible.
        lower(m.get("singh_solved", math.nan) + COMPARISON_GAP, m.get("base_solved", math.nan)),
        lower(m.get("singh_all_solved", math.nan) + COMPARISON_GAP, m.get("base_solved", math.nan)),
    ]


CONSTRAINT_NAMES = [
    "baseline decomposed >= 97 %",
    "six-modules exactly three >= 90 %",
    "twelve composites >= 90 %",
    "noise decomposed >= 90 %",
    "noise lower than baseline",
    "singh-rules solve C1-C3 on a share >= 0.3 below the baseline's",
    "singh-all-tasks solve C1-C3 on a share >= 0.3 below the baseline's",
]


CONSTRAINT_KEYS = ["base_decomposed", "six_three_used", "twelve_all", "noise_decomposed", "noise_lower", "singh_fails", "singh_all_fails"]


# --- one candidate ----------------------------------------------------------------------


def pinned_binary(src: Path, runs: Path) -> Path:
    """A copy of the binary named by its content, so a rebuild during the search changes no
    candidate's code."""
    digest = hashlib.sha256(src.read_bytes()).hexdigest()[:12]
    dst = runs / "bin" / f"cqlarm-{digest}"
    if not dst.exists():
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst.with_suffix(".tmp"))
        os.replace(dst.with_suffix(".tmp"), dst)
    return dst


def sweep_cmd(binary: Path, what: list[str], first_seed: int, seeds: int, out: Path, sets: dict[str, float], extra: list[str] = ()) -> list[str]:
    """The `cqlarm sweep` of `what` (`--plan P` or `--preset NAME`) on seeds first_seed.. with
    the candidate's `--set` values, quiet; `--resume` when `out` already holds a sweep, so a
    killed worker's candidate continues from its checkpoints."""
    cmd = [str(binary), "sweep", *what, "--seeds", str(seeds), "--first-seed", str(first_seed), "--out", str(out), "--quiet", *extra]
    for k, v in sets.items():
        cmd += ["--set", set_arg(k, v)]
    if (out / "manifest.json").exists():
        cmd.append("--resume")
    return cmd


def evaluate(trial, args, binary: Path) -> float:
    import optuna

    sets = space(trial)
    # Named by its parameters and its plan (a plan's variants cannot change under --resume).
    key = hashlib.sha256(json.dumps({**sets, "plan": PLAN.name}, sort_keys=True).encode()).hexdigest()[:10]
    out = Path(args.runs) / f"candidate-{key}"
    trial.set_user_attr("dir", str(out))
    trial.set_user_attr("set", sets)
    trial.set_user_attr("binary", binary.name)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    extra = []
    if args.threads:
        extra += ["--threads", str(args.threads)]
    if args.trials_per_cycle:
        extra += ["--trials-per-cycle", str(args.trials_per_cycle)]
    cmd = sweep_cmd(binary, ["--plan", str(PLAN)], args.first_seed, args.seeds, out, sets, extra)
    log = open(out.parent / f"candidate-{key}.log", "a")
    print(f"trial {trial.number}: {' '.join(cmd[1:])}", file=log, flush=True)
    print(f"[{time.strftime('%H:%M:%S')}] trial {trial.number} -> {out.name}: " + ", ".join(f"{k.split('.')[1]}={v:.4g}" if isinstance(v, float) else f"{k.split('.')[1]}={v}" for k, v in sets.items()), flush=True)
    started, cpu0 = time.time(), children_cpu()
    proc = subprocess.Popen(cmd, stdout=log, stderr=log)
    reported = set()
    try:
        while proc.poll() is None:
            time.sleep(10)
            est = claim1_estimate(out, seeds)
            if est is None:
                continue
            cycle, value = est
            if cycle in reported or cycle > PHASE1:
                continue
            reported.add(cycle)
            trial.report(value, cycle)
            if trial.should_prune() and not args.no_prune:
                proc.send_signal(signal.SIGTERM)  # the sweep stops at a clean point
                proc.wait()
                trial.set_user_attr("pruned_at", cycle)
                trial.set_user_attr("cpu_seconds", children_cpu() - cpu0)
                trial.set_user_attr("wall_seconds", time.time() - started)
                drop_checkpoints(out)
                print(f"[{time.strftime('%H:%M:%S')}] trial {trial.number} pruned at cycle {cycle} (claim-1 estimate {value:.2f})", flush=True)
                raise optuna.TrialPruned()
    except optuna.TrialPruned:
        raise
    except BaseException:
        trial.set_user_attr("interrupted", True)
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            proc.wait()
        raise
    if proc.returncode != 0:
        raise RuntimeError(f"the sweep of trial {trial.number} failed ({proc.returncode}); see {log.name}")
    report = out / "report"
    r = subprocess.run([str(binary), "report", str(out), "--out", str(report)], stdout=log, stderr=log)
    if r.returncode != 0:
        raise RuntimeError(f"the report of trial {trial.number} failed; see {log.name}")
    ensure_claims(report, binary)
    m = measures(report)
    trial.set_user_attr("measures", m)
    c = constraints_of(m)
    trial.set_user_attr("constraints", c)
    for name, v in zip(CONSTRAINT_KEYS, c):
        trial.set_constraint(name, v)
    trial.set_user_attr("cpu_seconds", children_cpu() - cpu0)
    trial.set_user_attr("wall_seconds", time.time() - started)
    drop_checkpoints(out)
    value = objective_of(m)
    print(f"[{time.strftime('%H:%M:%S')}] trial {trial.number} done: objective {value:.3f}, " + ", ".join(f"{k} {v:.3g}" for k, v in m.items()), flush=True)
    return value


def children_cpu() -> float:
    """User + system CPU seconds of this worker's finished children (the sweeps, the reports)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def drop_checkpoints(sweep: Path):
    """The 8 MB of weights per learner are needed only to resume: a finished or pruned
    candidate keeps its metrics, summaries and report."""
    for p in sweep.glob("*/seed-*/checkpoint.bin"):
        p.unlink()


# --- commands ---------------------------------------------------------------------------


def open_study(storage_url: str, create: bool, known: bool = True):
    import optuna
    from optuna.storages import RDBStorage, RetryHeartbeatStaleTrialCallback

    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    storage = RDBStorage(storage_url, heartbeat_interval=60, grace_period=180, heartbeat_stale_trial_callback=RetryHeartbeatStaleTrialCallback(max_retry=2))
    if not create:
        return optuna.load_study(study_name=STUDY, storage=storage)
    # The sampler's seed moves on with the study: one fixed seed made every new worker (a
    # restart, or each task of an array) draw the same start-up points again (trials 6 and 7
    # of the first session repeated trial 5's).
    try:
        done = len(optuna.load_study(study_name=STUDY, storage=storage).trials)
    except KeyError:
        done = 0
    sampler = optuna.samplers.TPESampler(seed=20261218 + done + os.getpid(), n_startup_trials=6, multivariate=True)
    pruner = optuna.pruners.ThresholdPruner(upper=PRUNE_ABOVE, n_warmup_steps=PRUNE_FROM - 1)
    study = optuna.create_study(study_name=STUDY, storage=storage, sampler=sampler, pruner=pruner, direction="minimize", load_if_exists=True)
    if known and not study.trials:
        for p in KNOWN:
            study.enqueue_trial(p)
    return study


def requeue_interrupted(study):
    """A trial stopped by a signal (SIGTERM, Ctrl-C) is marked failed by optuna; it is given
    again, with the same parameters, unless a trial with them already exists. Its sweep then
    continues from its checkpoints. (A worker killed outright leaves its trial RUNNING: the
    stale heartbeat fails it and RetryFailedTrialCallback gives it again.)"""
    import optuna

    S = optuna.trial.TrialState
    live = [t.params for t in study.trials if t.state != S.FAIL]
    waiting = [t.system_attrs.get("fixed_params", {}) for t in study.trials if t.state == S.WAITING]
    for t in study.trials:
        if t.state == S.FAIL and t.user_attrs.get("interrupted") and t.params not in live and t.params not in waiting:
            study.enqueue_trial(t.params)
            waiting.append(t.params)


def cmd_run(args):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    runs = Path(args.runs)
    runs.mkdir(parents=True, exist_ok=True)
    src = Path(args.cqlarm)
    if not src.exists():
        sys.exit(f"error: no cqlarm binary at {src} (cargo build --release first, or --cqlarm PATH)")
    binary = pinned_binary(src, runs)
    study = open_study(args.storage, create=True)
    # A trial left RUNNING by a killed worker is failed by its stale heartbeat, then retried.
    optuna.storages.fail_stale_trials(study)
    done = sum(t.state.is_finished() for t in study.trials)
    print(f"study {STUDY} in {args.storage}: {len(study.trials)} trials so far ({done} finished); binary {binary.name}", flush=True)

    stop = {"now": False}

    def on_term(signum, frame):
        stop["now"] = True
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    requeue_interrupted(study)
    try:
        for _ in range(args.trials):
            study.optimize(lambda t: evaluate(t, args, binary), n_trials=1, catch=(RuntimeError,))
            if stop["now"]:
                break
    except KeyboardInterrupt:
        print("stopped: the running trial is left to be retried by the next `run`", flush=True)


def rows(study):
    import optuna

    out = []
    for t in study.trials:
        if t.state == optuna.trial.TrialState.COMPLETE:
            c = t.user_attrs.get("constraints", [])
            out.append((t, t.value, sum(max(x, 0.0) for x in c)))
    return out


def cmd_best(args):
    import optuna

    study = open_study(args.storage, create=False)
    states = [t.state for t in study.trials]
    count = lambda s: sum(x == s for x in states)  # noqa: E731
    cpu = sum(t.user_attrs.get("cpu_seconds", 0.0) for t in study.trials)
    S = optuna.trial.TrialState
    print(f"{len(states)} trials: {count(S.COMPLETE)} complete, {count(S.PRUNED)} pruned, {count(S.FAIL)} failed, {count(S.RUNNING)} running; {cpu / 3600:.2f} CPU hours recorded")
    ranked = sorted(rows(study), key=lambda r: (r[2] > 0, r[2], r[1]))
    for t, value, violation in ranked[: args.top]:
        m = t.user_attrs["measures"]
        s = t.params
        print(
            f"#{t.number:<3} objective {value:6.3f} {'feasible' if violation == 0 else f'violates {violation:.2f}'}: "
            f"σ {s['sigma']:.3f} α_Q/σ² {s['q_step']:.3f} α_g {s['gating_rate']:.4f} α_b/α_g {s['bias_ratio']:.3f} β {s['beta_start']:.1f}→{s['beta_end']:.0f} w {s['init_weight']:.4f} "
            f"selection {s.get('selection', 'step')}"
        )
        if "confirmation" in t.user_attrs:
            c = t.user_attrs["confirmation"]
            print(f"      confirmed on seeds {c['seeds']}: {'passes' if c['passes'] else 'fails'} ({', '.join(f'{k} {v}' for k, v in c['verdicts'].items())})")
        print(
            f"      claim 1 {m['claim1_divergence']:.0f} (50–75), claim 2 +{m['claim2_composite_divergence']:.0f} (≤ 25), recovery {m['claim3_recovery']:.0f} (15–35), "
            f"drop {m['claim3_drop_ratio']:.2f}, dip {m['fig4_dip']:.2f}; decomposed base {m['base_decomposed']:.2f} six-three {m['six_three_used']:.2f} "
            f"twelve {m['twelve_all']:.2f} noise {m['noise_decomposed']:.2f} (success {m['noise_success_300']:.3f} vs {m['base_success_300']:.3f}); "
            f"singh C1–C3 {m.get('singh_greedy_C', math.nan):.3f} vs {m['base_greedy_C']:.3f} (decomposed {m.get('singh_decomposed', math.nan):.2f})"
        )
    if args.json:
        best = ranked[0][0] if ranked else None
        print(json.dumps({"number": best.number, "set": best.user_attrs["set"], "measures": best.user_attrs["measures"]} if best else {}, indent=1))


def cmd_enqueue(args):
    """Put a hand-chosen point (a hypothesis) into the study: the next worker runs it first.
    Unnamed parameters take the records' set (KNOWN[0])."""
    study = open_study(args.storage, create=True)
    point = dict(KNOWN[0])
    for item in args.params:
        name, sep, value = item.partition("=")
        if not sep or name not in point:
            sys.exit(f"error: {item!r} is not NAME=VALUE with NAME one of {', '.join(point)}")
        if name == "selection":
            if value not in SELECTION:
                sys.exit(f"error: {item!r}: the selection is one of {', '.join(SELECTION)}")
            point[name] = value
            continue
        try:
            point[name] = float(value)
        except ValueError:
            sys.exit(f"error: {item!r}: {value!r} is not a number")
    for name, (lo, hi, _) in SPACE.items():
        if not lo <= point[name] <= hi:
            sys.exit(f"error: {name}={point[name]} is outside the search space [{lo}, {hi}]")
    study.enqueue_trial(point)
    print("enqueued: " + ", ".join(f"{k}={v:g}" for k, v in point.items()))


def singh_report(t, args) -> Path:
    """For a complete trial of a study before fidelity-3 (its candidate ran the records' four
    presets only): runs `singh-rules` on the same seeds with the same --set values beside its
    sweep, and reports over both; returns the joint report's directory."""
    old = Path(t.user_attrs["dir"])
    joint = old / "report-fidelity-3"
    if (joint / "data" / "per_seed.csv").exists():
        return joint
    seeds = json.loads((old / "manifest.json").read_text())["plan"]["seeds"]
    runs = old.parent
    binary = pinned_binary(Path(args.cqlarm), runs)
    out = runs / f"{old.name}-singh-rules"
    cmd = sweep_cmd(binary, ["--preset", "singh-rules"], seeds[0], len(seeds), out, t.user_attrs["set"])
    with open(runs / f"{old.name}-singh-rules.log", "a") as log:
        print(f"[{time.strftime('%H:%M:%S')}] #{t.number}: singh-rules on seeds {seeds[0]}..{seeds[-1]} -> {out.name}", flush=True)
        if subprocess.run(cmd, stdout=log, stderr=log).returncode != 0:
            sys.exit(f"error: the singh-rules sweep of #{t.number} failed; see {log.name}")
        drop_checkpoints(out)
        if subprocess.run([str(binary), "report", str(old), str(out), "--out", str(joint)], stdout=log, stderr=log).returncode != 0:
            sys.exit(f"error: the joint report of #{t.number} failed; see {log.name}")
    return joint


def cmd_rescore(args):
    """Copies the trials of study `--from` into this study, each complete one re-scored from
    its saved report by today's measures (objective and constraints), each pruned one as it
    was; a trial waiting to run is enqueued again. For a change of rule: the runs stay, their
    scores follow the rule."""
    import optuna

    old = optuna.load_study(study_name=args.source, storage=args.storage)
    new = open_study(args.storage, create=True, known=False)
    if new.trials:
        sys.exit(f"error: study {STUDY} already holds {len(new.trials)} trials; rescore fills an empty one")
    S = optuna.trial.TrialState
    dist = distributions()
    copied = {"complete": 0, "pruned": 0, "waiting": 0}
    for t in old.trials:
        attrs = dict(t.user_attrs, rescored_from=f"{args.source} #{t.number}")
        if t.state == S.COMPLETE:
            report = singh_report(t, args) if args.complete else Path(t.user_attrs["dir"]) / "report"
            m = measures(report)
            c = constraints_of(m)
            attrs.update(measures=m, constraints=c)
            system = {f"constraints:{k}": v for k, v in zip(CONSTRAINT_KEYS, c)}
            new.add_trial(optuna.trial.create_trial(state=S.COMPLETE, params=t.params, distributions=dist, value=objective_of(m), user_attrs=attrs, system_attrs=system))
            copied["complete"] += 1
            print(f"{args.source} #{t.number} -> objective {t.value:.3f} then, {objective_of(m):.3f} now; constraints " + ", ".join(f"{k} {v:+.2f}" for k, v in zip(CONSTRAINT_KEYS, c)))
        elif t.state == S.PRUNED:
            new.add_trial(optuna.trial.create_trial(state=S.PRUNED, params=t.params, distributions=dist, value=None, intermediate_values=t.intermediate_values, user_attrs=attrs))
            copied["pruned"] += 1
        elif t.state == S.WAITING or (t.state == S.FAIL and t.user_attrs.get("interrupted") and t.params and t.params not in [u.params for u in old.trials if u.state in (S.COMPLETE, S.PRUNED)]):
            params = t.params or t.system_attrs.get("fixed_params", {})
            if params:
                new.enqueue_trial(params)
                copied["waiting"] += 1
    print(f"study {STUDY}: {copied['complete']} complete and {copied['pruned']} pruned trials copied from {args.source}, {copied['waiting']} enqueued")


def cmd_confirm(args):
    """The rule that chooses the default: a candidate's records' plans (every preset) on the 16
    confirmation seeds 1004-1019, reported, and every row of the claims table but 3b
    reproduced. The candidate is a trial of the study (`--trial N`, whose result is stored
    with it) or a point (`NAME=VALUE ...`, the rest the records' set)."""
    runs = Path(args.runs)
    binary = pinned_binary(Path(args.cqlarm), runs)
    study = None
    if args.trial is not None:
        study = open_study(args.storage, create=False)
        t = next((t for t in study.trials if t.number == args.trial), None)
        if t is None or "set" not in t.user_attrs:
            sys.exit(f"error: study {STUDY} has no trial #{args.trial} with a parameter set")
        sets = t.user_attrs["set"]
    else:
        point = dict(KNOWN[0])
        for item in args.params:
            name, sep, value = item.partition("=")
            if not sep or name not in point:
                sys.exit(f"error: {item!r} is not NAME=VALUE with NAME one of {', '.join(point)}")
            point[name] = value if name == "selection" else float(value)
        if point["selection"] not in SELECTION:
            sys.exit(f"error: selection={point['selection']!r} is not one of {', '.join(SELECTION)}")
        sets = sets_of(point)
    first, n = CONFIRM_SEEDS
    key = hashlib.sha256(json.dumps(sets, sort_keys=True).encode()).hexdigest()[:10]
    out = runs / f"confirm-{key}"
    out.mkdir(parents=True, exist_ok=True)
    print(f"[{time.strftime('%H:%M:%S')}] confirming on seeds {first}-{first + n - 1} -> {out}: " + ", ".join(f"{k}={v}" for k, v in sets.items()), flush=True)
    started, cpu0 = time.time(), children_cpu()
    with open(out / "confirm.log", "a") as log:
        for name, plan in RECORD_PLANS.items():
            cmd = sweep_cmd(binary, ["--plan", str(plan)], first, n, out / name, sets, ["--threads", str(args.threads)] if args.threads else [])
            print(" ".join(cmd[1:]), file=log, flush=True)
            if subprocess.run(cmd, stdout=log, stderr=log).returncode != 0:
                sys.exit(f"error: the {name} sweep failed; see {log.name}")
            drop_checkpoints(out / name)
        if subprocess.run([str(binary), "report", str(out / "paper"), str(out / "comparisons"), "--out", str(out / "report")], stdout=log, stderr=log).returncode != 0:
            sys.exit(f"error: the report failed; see {log.name}")
    claims = claims_of(out / "report")
    verdicts = {k: v["verdict"] for k, v in claims.items()}
    passes = all(v == "reproduced" for k, v in verdicts.items() if k != "3b")
    result = {"seeds": f"{first}-{first + n - 1}", "set": sets, "verdicts": verdicts, "passes": passes, "measures": measures(out / "report"), "cpu_seconds": children_cpu() - cpu0, "wall_seconds": time.time() - started, "dir": str(out)}
    (out / "confirmation.json").write_text(json.dumps(result, indent=1))
    if study is not None:
        study._storage.set_trial_user_attr(t._trial_id, "confirmation", result)
    print(open(out / "report" / "claims.md").read().split("\n### In full")[0])
    print(f"{'passes' if passes else 'fails'}: every row but 3b reproduced on seeds {first}-{first + n - 1}: {passes}; {result['cpu_seconds'] / 3600:.2f} CPU hours, {result['wall_seconds'] / 60:.0f} min")


def cmd_plot(args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    study = open_study(args.storage, create=False)
    r = rows(study)
    if not r:
        sys.exit("error: no complete trial to plot yet")
    fig, axes = plt.subplots(1, 4, figsize=(20, 4.6))
    div = [t.user_attrs["measures"]["claim1_divergence"] for t, _, _ in r]
    for ax, key, label in zip(axes[:2], ("six_three_used", "noise_decomposed"), ("six-modules: exactly three used (fraction of seeds)", "noise: C1–C3 decomposed (fraction of seeds)")):
        y = [t.user_attrs["measures"][key] for t, _, _ in r]
        feas = [v == 0 for _, _, v in r]
        ax.axvspan(*CLAIM1, color="tab:green", alpha=0.12, label="the paper's window")
        ax.scatter([d for d, f in zip(div, feas) if f], [v for v, f in zip(y, feas) if f], c="tab:blue", label="feasible")
        ax.scatter([d for d, f in zip(div, feas) if not f], [v for v, f in zip(y, feas) if not f], c="tab:red", marker="x", label="violates a constraint")
        # The Pareto front: later divergence against a higher rate, both wanted.
        pts = sorted(zip(div, y), key=lambda p: -p[0])
        front, best = [], -1.0
        for d, v in pts:
            if math.isfinite(d) and v > best:
                front.append((d, v))
                best = v
        if front:
            ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="k", lw=1, label="front")
        ax.set_xlabel("baseline: elemental gating divergence (median cycle)")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
    ax = axes[2]
    rec = [t.user_attrs["measures"]["claim3_recovery"] for t, _, _ in r]
    ax.axvspan(*CLAIM1, color="tab:green", alpha=0.12)
    ax.axhspan(*CLAIM3, color="tab:green", alpha=0.12)
    ax.scatter(div, rec, c=[v for _, v, _ in r], cmap="viridis")
    ax.set_xlabel("baseline: elemental gating divergence (median cycle)")
    ax.set_ylabel("baseline: recovery (median cycles into phase 2)")
    # Claim 8's side: Singh's rules must fail on the composites (a gap of >= 0.2 below CQ-L's).
    ax = axes[3]
    gap = [t.user_attrs["measures"].get("base_greedy_C", math.nan) - t.user_attrs["measures"].get("singh_greedy_C", math.nan) for t, _, _ in r]
    known = [(d, g, v) for d, g, (_, _, v) in zip(div, gap, r) if math.isfinite(g)]
    ax.axvspan(*CLAIM1, color="tab:green", alpha=0.12)
    ax.axhspan(COMPARISON_GAP, 1.0, color="tab:green", alpha=0.12, label="claim 8 holds")
    ax.scatter([d for d, _, v in known if v == 0], [g for _, g, v in known if v == 0], c="tab:blue", label="feasible")
    ax.scatter([d for d, _, v in known if v > 0], [g for _, g, v in known if v > 0], c="tab:red", marker="x", label="violates a constraint")
    ax.set_ylim(-0.1, 1.05)
    ax.set_xlabel("baseline: elemental gating divergence (median cycle)")
    ax.set_ylabel("C1–C3 greedy: CQ-L's minus Singh's rules' (medians)")
    ax.legend(fontsize=8)
    fig.suptitle(f"fidelity search: {len(r)} complete trials on calibration seeds (colour: objective)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--storage", default=STORAGE, help="optuna storage URL (default: study.db beside this script)")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="start or continue the search")
    r.add_argument("--trials", type=int, default=1000, help="trials this worker runs before it stops")
    r.add_argument("--seeds", type=int, default=4, help="calibration seeds per candidate and preset")
    r.add_argument("--first-seed", type=int, default=1000)
    r.add_argument("--threads", type=int, default=0, help="threads of each sweep (default: cqlarm's, one per core)")
    r.add_argument("--trials-per-cycle", type=int, default=0, help="fewer trials per cycle than the paper's 5,000: a smoke test of the driver, not a search")
    r.add_argument("--no-prune", action="store_true", help="run every candidate to the end (a smoke test)")
    r.add_argument("--runs", default=str(ROOT / "runs/search"), help="where the candidates' sweeps go")
    r.add_argument("--cqlarm", default=str(ROOT / "target/release/cqlarm"))
    b = sub.add_parser("best", help="print the best candidates (feasible first)")
    b.add_argument("--top", type=int, default=10)
    b.add_argument("--json", action="store_true", help="also print the best one's --set values as JSON")
    rs = sub.add_parser("rescore", help=f"fill study {STUDY} with another study's trials, re-scored from their reports")
    rs.add_argument("--from", dest="source", default="fidelity-2", help="the study to copy (default: fidelity-2)")
    rs.add_argument("--complete", action="store_true", help="run the presets a candidate lacks today (singh-rules) for each complete trial, on its seeds, and score the joint report")
    rs.add_argument("--cqlarm", default=str(ROOT / "target/release/cqlarm"))
    e = sub.add_parser("enqueue", help="put a hand-chosen point into the study (run first by the next worker)")
    e.add_argument("params", nargs="+", metavar="NAME=VALUE", help="e.g. gating_rate=0.0012 init_weight=0.03; the rest take the records' set")
    c = sub.add_parser("confirm", help="the default's rule: a candidate's records' plans on seeds 1004-1019, every row but 3b reproduced")
    c.add_argument("--trial", type=int, help="a trial of the study (its result is stored with it)")
    c.add_argument("params", nargs="*", metavar="NAME=VALUE", help="or a point: e.g. gating_rate=0.0035 bias_ratio=0.4 selection=stage; the rest the records' set")
    c.add_argument("--threads", type=int, default=0)
    c.add_argument("--runs", default=str(ROOT / "runs/search"))
    c.add_argument("--cqlarm", default=str(ROOT / "target/release/cqlarm"))
    f = sub.add_parser("plot", help="the trade-off figure")
    f.add_argument("--out", default=str(HERE / "front.png"))
    args = p.parse_args()
    if args.first_seed < 1000 if hasattr(args, "first_seed") else False:
        sys.exit("error: --first-seed below 1000: the calibration seeds are 1000 and up (0-31 are the reported ones)")
    {"run": cmd_run, "best": cmd_best, "enqueue": cmd_enqueue, "rescore": cmd_rescore, "confirm": cmd_confirm, "plot": cmd_plot}[args.cmd](args)


if __name__ == "__main__":
    main()
