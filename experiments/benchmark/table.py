"""A first look at the benchmark's per-seed table (`summary.csv`), standard library only:
per learner and composite, the seeds whose greedy success is >= 0.8 and the median greedy
success; per learner, the IQM over every (seed, composite) score (scipy's trim_mean(0.25),
rliable's aggregate_iqm) and its diverged seeds. The intervals and the probability of
improvement are `cqlarm::stats::aggregate`'s, for `cqlarm report` to print.

    python3 experiments/benchmark/table.py experiments/benchmark/runs/summary.csv
"""

import csv
import statistics
import sys

COMPOSITES = ["C1", "C2", "C3", "T1T2", "T2T1", "T3T1", "T3T2", "T1T3T2", "T2T1T3", "T2T3T1", "T3T1T2", "T3T2T1"]


def iqm(values):
    v = sorted(values)
    k = len(v) // 4
    return statistics.fmean(v[k : len(v) - k])


rows = list(csv.DictReader(open(sys.argv[1])))
learners = list(dict.fromkeys(r["variant"] for r in rows))
print("| learner | seeds | diverged | IQM over composites × seeds | " + " | ".join(COMPOSITES) + " |")
print("|---|---:|---:|---:|" + "---|" * len(COMPOSITES))
for name in learners:
    mine = [r for r in rows if r["variant"] == name]
    cells = []
    scores = []
    for c in COMPOSITES:
        g = [float(r[f"greedy_{c}"]) for r in mine]
        scores += g
        cells.append(f"{sum(x >= 0.8 for x in g)}/{len(g)}, {statistics.median(g):.2f}")
    diverged = sum(r["diverged"] == "true" for r in mine)
    print(f"| {name} | {len(mine)} | {diverged} | {iqm(scores):.3f} | " + " | ".join(cells) + " |")
