#!/usr/bin/env python3
"""Per-setting summary of calibrate's JSON lines: mean and min greedy success over seeds
on the elemental and composite tasks, and how many seeds decomposed every composite.

  python3 experiments/archive/calibration-first/summarize.py results.jsonl
"""
import json
import sys
from collections import defaultdict

rows = defaultdict(list)
for line in open(sys.argv[1]):
    if line.startswith("{"):
        r = json.loads(line)
        rows[r["setting"]].append(r)
print("| setting | seeds | elemental mean | elemental min | composite mean | composite min | all decomposed | agent steps (M) |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
for setting, rs in sorted(rows.items()):
    el = [v for r in rs for k, v in r["greedy"].items() if k.startswith("T") and len(k) == 2]
    co = [v for r in rs for k, v in r["greedy"].items() if not (k.startswith("T") and len(k) == 2)]
    dec = sum(all(r["decomposed"]) for r in rs)
    steps = sum(r["agent_steps"] for r in rs) / len(rs) / 1e6
    print(f"| {setting or 'default'} | {len(rs)} | {sum(el)/len(el):.3f} | {min(el):.3f} | {sum(co)/len(co):.3f} | {min(co):.3f} | {dec}/{len(rs)} | {steps:.2f} |")
