"""The selection probe's table: per variant of `selection.toml`, the measures the selection
rule could move, from the report's per-seed table (`data/per_seed.csv`; the claims table
judges only the first variant of each preset).

    python3 experiments/calibration/probes/selection.py runs/probes/selection/report \
        [runs/probes/selection experiments/calibration/probes/selection.png]   # and the figure
"""
import csv
import math
import statistics
import sys
from pathlib import Path

PAPER3 = ("C1", "C2", "C3")


def table(report):
    out = {}
    with open(Path(report) / "data" / "per_seed.csv", newline="") as f:
        for r in csv.DictReader(f):
            v = float(r["value"]) if r["value"] else math.nan
            out.setdefault(r["variant"], {}).setdefault(int(r["seed"]), {})[r["measure"]] = v
    return out


def med(xs):
    xs = [x for x in xs if math.isfinite(x)]
    return f"{statistics.median(xs):g} ({min(xs):g}–{max(xs):g})" if xs else "never"


def main(report):
    t = table(report)
    print("| variant | seeds | elemental divergence (last of T1–T3) | recovery (cycles into phase 2) | C1–C3 decomposed | C1–C3 solved (≥ 0.8) | C1–C3 greedy (median) | T1–T3 greedy (median) | exactly three modules |")
    print("|---|---:|---|---|---:|---:|---:|---:|---:|")
    for name, seeds in t.items():
        rows = list(seeds.values())
        n = len(rows)
        div = [max(r.get(f"divergence_T{i}", math.nan) for i in (1, 2, 3)) if all(math.isfinite(r.get(f"divergence_T{i}", math.nan)) for i in (1, 2, 3)) else math.nan for r in rows]
        rec = [r.get("recovery", math.nan) - 200 for r in rows]
        dec = [all(r.get(f"decomposed_{c}") == 1.0 for c in PAPER3) for r in rows]
        gc = [statistics.mean(r.get(f"greedy_{c}", math.nan) for c in PAPER3) for r in rows]
        ge = [statistics.mean(r.get(f"greedy_T{i}", math.nan) for i in (1, 2, 3)) for r in rows]
        solved = [d and g >= 0.8 for d, g in zip(dec, gc)]
        three = [r.get("modules_used") == 3.0 for r in rows]
        print(f"| {name} | {n} | {med(div)} | {med(rec)} | {sum(dec)}/{n} | {sum(solved)}/{n} | {statistics.median(gc):.3f} | {statistics.median(ge):.3f} | {sum(three)}/{n} |")




def figure(report, runs, out):
    """Four panels, step against stage, one dot a seed: the baseline's recovery and
    divergence, six modules' modules used, Singh's rules' C1-C3 greedy success (both
    settings); and the baseline's arrivals from C3's last stage (row 011) per phase-2 cycle,
    median over seeds, from the runs' metrics.csv (the plateau the selection rule sets)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = table(report)
    fig, ax = plt.subplots(1, 5, figsize=(24, 4.4))

    def dots(a, pairs, measure, label):
        for k, (step, stage) in enumerate(pairs):
            for j, (name, colour) in enumerate(((step, "tab:blue"), (stage, "tab:orange"))):
                ys = [measure(r) for r in t[name].values()]
                a.scatter([2 * k + j + (i - 3.5) * 0.04 for i in range(len(ys))], ys, c=colour, s=18, label=("step" if j == 0 else "stage") if k == 0 else None)
        a.set_xticks([2 * k + 0.5 for k in range(len(pairs))], [p[0].rsplit("-", 1)[0] for p in pairs])
        a.set_ylabel(label)

    dots(ax[0], [("baseline-step", "baseline-stage"), ("six-step", "six-stage"), ("singh-step", "singh-stage")], lambda r: r.get("recovery", math.nan) - 200, "recovery (cycles into phase 2)")
    ax[0].axhspan(15, 35, color="tab:green", alpha=0.12, label="row 3b's band")
    ax[0].legend(fontsize=8)
    dots(ax[1], [("baseline-step", "baseline-stage"), ("six-step", "six-stage")], lambda r: max(r.get(f"divergence_T{i}", math.nan) for i in (1, 2, 3)), "elemental divergence (last of T1-T3)")
    ax[1].axhspan(50, 75, color="tab:green", alpha=0.12)
    dots(ax[2], [("six-step", "six-stage")], lambda r: r.get("modules_used", math.nan), "six modules: modules used")
    dots(ax[3], [("baseline-step", "baseline-stage"), ("singh-step", "singh-stage"), ("singh-all-step", "singh-all-stage")], lambda r: statistics.mean(r.get(f"greedy_{c}", math.nan) for c in PAPER3), "C1-C3 greedy success (mean)")
    ax[3].axhline(0.8, color="k", lw=0.8, ls=":")
    for name, colour in (("baseline-step", "tab:blue"), ("baseline-stage", "tab:orange")):
        curves = []
        for seed_dir in sorted((Path(runs) / name).glob("seed-*")):
            with open(seed_dir / "metrics.csv", newline="") as f:
                rows = [r for r in csv.DictReader(f) if r["phase"] == "2"]
            curves.append([float(r["a_C3_011"]) for r in rows])
        n = min(map(len, curves))
        ax[4].plot(range(1, n + 1), [statistics.median(c[i] for c in curves) for i in range(n)], c=colour, label=name)
    ax[4].set_yscale("log")
    ax[4].set_xlim(0, 40)
    ax[4].set_xlabel("cycle of phase 2")
    ax[4].set_ylabel("arrivals from C3's row 011 (median over seeds)")
    ax[4].legend(fontsize=8)
    fig.suptitle("the stochastic switch drawn every step (step) or held through each stage (stage): α_g 0.0035, α_b 0.0014, calibration seeds 1004-1011")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1])
    if len(sys.argv) > 3:
        figure(sys.argv[1], sys.argv[2], sys.argv[3])
