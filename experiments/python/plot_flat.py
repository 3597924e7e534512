#!/usr/bin/env python3
"""The flat learner beside CQ-L, per env step: a table (stdout, markdown) and a figure.

    python experiments/python/plot_flat.py RESULTS_DIR CQL_SWEEP_DIR OUT.png

RESULTS_DIR holds flat_ppo.py's `ppo-<task>-seed<s>.jsonl` (a line per greedy evaluation), and
in `six-tasks/` the runs that learnt the six tasks together (`--train-on`, `greedy_by_task`);
CQL_SWEEP_DIR is a `cqlarm sweep` (its `baseline/seed-*/metrics.csv` and `summary.json`).
The x axis is logarithmic. CQ-L's is its agent steps on all six tasks together (trials × mean steps, summed over
cycles); the flat learner's is its env steps on the one task it learns. Both curves are
success during training (under exploration); the markers are greedy success on the 500
held-out starts (the flat learner's at each evaluation, CQ-L's at the end of its run).
"""
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy import stats  # noqa: E402

TASKS = ("T1", "C1", "C2", "C3")


def flat_runs(results: Path):
    runs = {}
    for f in sorted(results.glob("ppo-*-seed*.jsonl")):
        task, seed = f.stem.split("-")[1], int(f.stem.split("seed")[1])
        rows = [json.loads(line) for line in f.read_text().splitlines() if line.strip()]
        if rows:
            runs[(task, seed)] = pd.DataFrame(rows)
    return runs


def six_task_runs(results: Path):
    """The `--train-on` runs: per seed, a frame with env steps (all tasks together) and each
    task's greedy success."""
    runs = {}
    for f in sorted((results / "six-tasks").glob("ppo-*-seed*.jsonl")):
        rows = [json.loads(line) for line in f.read_text().splitlines() if line.strip()]
        if rows:
            runs[int(f.stem.split("seed")[1])] = pd.DataFrame([{"env_steps": r["env_steps"], **r["greedy_by_task"]} for r in rows])
    return runs


def first_at(df, column, threshold=0.9):
    hit = df[df[column] >= threshold]
    return f"{hit['env_steps'].iloc[0] / 1e6:.1f} M" if len(hit) else "never"


def cql_runs(sweep: Path):
    runs = {}
    for d in sorted((sweep / "baseline").glob("seed-*")):
        m = pd.read_csv(d / "metrics.csv")
        summary = json.loads((d / "summary.json").read_text())
        m["agent_steps"] = (m["trials"] * m["mean_steps"]).cumsum()
        runs[int(d.name.split("-")[1])] = (m, summary)
    return runs


def mean_ci(x):
    """The mean and its 95 % Student-t interval over seeds (the seed is the unit), the interval
    clipped to [0, 1], where a success rate lies."""
    if len(x) < 2:
        return f"{x.mean():.3f}"
    h = stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x))
    return f"{x.mean():.3f} ({max(x.mean() - h, 0):.3f}–{min(x.mean() + h, 1):.3f})"


def greedy_of(summary, task):
    return summary["greedy_success"].get(task)


def main():
    results, sweep, out = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    flat, six, cql = flat_runs(results), six_task_runs(results), cql_runs(sweep)
    fig, axes = plt.subplots(1, len(TASKS), figsize=(5 * len(TASKS), 4.2), sharey=True)
    print("| learner | task | seeds | env steps | greedy success at the end (per seed) | mean (95 % t-CI) | first evaluation ≥ 0.9 (env steps) | first subtask done, greedy at the end |")
    print("|---|---|---|---:|---|---|---|---|")
    for ax, task in zip(axes, TASKS):
        seeds = sorted(s for (t, s) in flat if t == task)
        for s in seeds:
            df = flat[(task, s)]
            ax.plot(df["env_steps"] / 1e6, df["train_success"], color="C1", alpha=0.8, label="flat PPO, training" if s == seeds[0] else None)
            ax.plot(df["env_steps"] / 1e6, df["greedy_success"], "o", color="C1", ms=3, label="flat PPO, greedy" if s == seeds[0] else None)
            if task != "T1":
                ax.plot(df["env_steps"] / 1e6, df["greedy_stage1"], "--", color="C1", alpha=0.8,
                        label="flat PPO, greedy: first subtask done" if s == seeds[0] else None)
        budgets = sorted({int(flat[(task, s)]["env_steps"].iloc[-1]) for s in seeds})
        for budget in budgets:  # a row per budget (runs of one length)
            group = [s for s in seeds if int(flat[(task, s)]["env_steps"].iloc[-1]) == budget]
            ends = np.array([flat[(task, s)]["greedy_success"].iloc[-1] for s in group])
            first = [first_at(flat[(task, s)], "greedy_success") for s in group]
            stage1 = "—" if task == "T1" else ", ".join(f"{flat[(task, s)]['greedy_stage1'].iloc[-1]:.3f}" for s in group)
            print(f"| flat PPO | {task} | {', '.join(map(str, group))} | {budget / 1e6:.1f} M (this task) | "
                  f"{', '.join(f'{e:.3f}' for e in ends)} | {mean_ci(ends)} | {', '.join(first)} | {stage1} |")
        if six:
            runs = sorted(six.items())
            for i, (s, df) in enumerate(runs):
                ax.plot(df["env_steps"] / 1e6, df[task], "x", color="C2", ms=4,
                        label="flat PPO on the six tasks, greedy (all six tasks' steps)" if i == 0 else None)
            ends = np.array([df[task].iloc[-1] for _, df in runs])
            print(f"| flat PPO, the six tasks together | {task} | {', '.join(str(s) for s, _ in runs)} | "
                  f"{np.mean([df['env_steps'].iloc[-1] for _, df in runs]) / 1e6:.1f} M (all six tasks) | "
                  f"{', '.join(f'{e:.3f}' for e in ends)} | {mean_ci(ends)} | "
                  f"{', '.join(first_at(df, task) for _, df in runs)} | — |")
        ends, total = [], []
        for i, (s, (m, summary)) in enumerate(sorted(cql.items())):
            col_t, col_s = f"trials_{task}", f"successes_{task}"
            seen = m[col_t] > 0
            ax.plot(m["agent_steps"][seen] / 1e6, m[col_s][seen] / m[col_t][seen], color="C0", alpha=0.8,
                    label="CQ-L, training (all six tasks' steps)" if i == 0 else None)
            g = greedy_of(summary, task)
            if g is not None:
                ax.plot([m["agent_steps"].iloc[-1] / 1e6], [g], "s", color="C0", ms=5, label="CQ-L, greedy at the end" if i == 0 else None)
                ends.append(g)
            total.append(m["agent_steps"].iloc[-1])
        if cql:
            print(f"| CQ-L (`--scale quick`) | {task} | {', '.join(map(str, sorted(cql)))} | "
                  f"{np.mean(total) / 1e6:.2f} M (all six tasks) | {', '.join(f'{e:.3f}' for e in ends)} | "
                  f"{mean_ci(np.array(ends))} | — | — |")
        ax.set_title(task)
        ax.set_xscale("log")  # CQ-L's run and the flat learner's differ by more than 10x
        ax.set_xlim(0.01, 30)
        ax.set_xlabel("env steps (M, log scale)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success")
    labelled = {}  # one legend for the figure, below the panels, each label once
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels()):
            labelled.setdefault(label, h)
    fig.legend(labelled.values(), labelled.keys(), loc="lower center", ncol=len(labelled), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(out, dpi=110)
    print(f"\nwrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main()
