"""The one timing loop of the peer benches: calibrate a chunk count to about `target_s`, then
time `repeats` runs and return the median rate (steps/s), its seconds and every run's rate;
`measure.cpu_util` is the process's CPU time over wall time across the timed runs (2.0 = both
cores)."""

import os
import time


def measure(run_chunk, steps_per_chunk, target_s, repeats=3):
    """Calibrate, then time `repeats` runs of ~target_s each; return median."""
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            run_chunk()
        dt = time.perf_counter() - t0
        if dt >= 0.3:
            break
        n *= 2
    chunks = max(1, int(round(n * target_s / dt)))
    runs = []
    cpu0, wall0 = os.times(), time.perf_counter()
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(chunks):
            run_chunk()
        dt = time.perf_counter() - t0
        runs.append((chunks * steps_per_chunk / dt, dt))
    cpu1, wall1 = os.times(), time.perf_counter()
    # process CPU time / wall time over the timed repeats (2.0 = both cores)
    measure.cpu_util = round((cpu1.user + cpu1.system - cpu0.user
                              - cpu0.system) / (wall1 - wall0), 2)
    runs.sort()
    rate, secs = runs[len(runs) // 2]
    return rate, secs, [r for r, _ in runs]
