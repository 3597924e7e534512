#!/usr/bin/env python3
"""Ratio table: cqlarm's arm_step criterion results against the peers' results.jsonl (which
holds cqlarm's own Python face, bench_cqlarm.py, as the peer "cqlarm-python").

  python3 compare.py /tmp/peers-results/results.jsonl target/criterion
"""
import json
import os
import sys


def criterion_rate(root, group, bench):
    """Substeps per second of one criterion bench (mean time, elements per iteration)."""
    d = os.path.join(root, group, bench, "new")
    est = json.load(open(os.path.join(d, "estimates.json")))
    meta = json.load(open(os.path.join(d, "benchmark.json")))
    elements = meta["throughput"]["Elements"]
    return elements / (est["mean"]["point_estimate"] * 1e-9)


def main():
    peers_path, crit = sys.argv[1], sys.argv[2]
    peers = {}
    for line in open(peers_path):
        if line.startswith("{"):
            r = json.loads(line)
            if "rk4_steps_per_s" in r:
                peers[(r["peer"], r["config"])] = r["rk4_steps_per_s"]
    ours = {"reference f64, 1 arm, 1 thread": criterion_rate(crit, "reference_f64", "one_arm")}
    for t in (1, 2):
        for b in (1, 64, 1024, 16384):
            ours[f"lanes f32, B={b}, {t} thread(s)"] = criterion_rate(crit, f"lanes_f32_threads_{t}", str(b))
    for t in (1, 2):
        for b in (1, 1024, 16384):
            try:
                ours[f"env (Rust, cqlarm::env), B={b}, {t} thread(s)"] = criterion_rate(crit, f"env_step_threads_{t}", str(b))
            except FileNotFoundError:
                pass
    best_gymnax = max((v for (p, c), v in peers.items() if p == "gymnax"), default=float("nan"))
    ref = ours["reference f64, 1 arm, 1 thread"]
    print("| implementation | RK4 substeps/s | × best gymnax | × cqlarm f64 reference |")
    print("|---|---:|---:|---:|")
    for (p, c), v in sorted(peers.items(), key=lambda kv: kv[1]):
        print(f"| {p} {c} | {v:.3g} | {v / best_gymnax:.2f} | {v / ref:.2f} |")
    for name, v in ours.items():
        print(f"| cqlarm {name} | {v:.3g} | {v / best_gymnax:.2f} | {v / ref:.2f} |")
    # The Python face against its targets (issue 28): its overhead on the kernel bench at
    # 16,384 envs, and its speed against EnvPool's best and gymnax's jitted env.step.
    py = {c: v for (p, c), v in peers.items() if p == "cqlarm-python"}
    if py:
        print()
        print("| cqlarm from Python | RK4 substeps/s | × kernel bench (same B, threads) | × best EnvPool | × best gymnax env.step |")
        print("|---|---:|---:|---:|---:|")
        best_envpool = max((v for (p, c), v in peers.items() if p == "envpool"), default=float("nan"))
        best_step = max((v for (p, c), v in peers.items() if p == "gymnax" and "env.step" in c), default=float("nan"))
        for c, v in sorted(py.items(), key=lambda kv: kv[1]):
            b = int(c.split("num_envs=")[1].split("/")[0])
            t = int(c.split("threads=")[1])
            kernel = ours.get(f"lanes f32, B={b}, {t} thread(s)", float("nan"))
            print(f"| {c} | {v:.3g} | {v / kernel:.2f} | {v / best_envpool:.1f} | {v / best_step:.1f} |")


if __name__ == "__main__":
    main()
