#!/usr/bin/env python3
"""cqlarm from Python: `cqlarm.ArmVectorEnv.step` with random actions (NEXT_STEP autoreset),
with fresh arrays every step (`--copy true`, the default) or the persistent buffers
(`--copy false`), timed by the same `measure` loop as the EnvPool bench.

One env step is one control period: 25 RK4 substeps (T_c 0.05 s / h 0.002 s), so
rk4_steps_per_s = 25 × env_steps_per_s, the unit compare.py puts every row in.

Configs: num_envs in {1, 1024, 16384} x threads in {1, 2}.
"""
import argparse
import json
import os
import warnings

import numpy as np

from timing import measure

warnings.filterwarnings("ignore")

RK4_PER_ENV_STEP = 25


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--num-envs", type=int, nargs="*", default=[1, 1024, 16384])
    ap.add_argument("--num-threads", type=int, nargs="*", default=[1, 2])
    ap.add_argument("--copy", choices=["true", "false"], nargs="*", default=["true"])
    args = ap.parse_args()
    try:
        import cqlarm
    except Exception as e:  # noqa: BLE001
        print(json.dumps({"peer": "cqlarm-python", "error": f"import failed: {e!r}"}))
        return
    for nt, ne, copy in ((nt, ne, c == "true") for nt in args.num_threads for ne in args.num_envs for c in args.copy):
        env = cqlarm.ArmVectorEnv(ne, task={"T1": 1, "T2": 1, "T3": 1, "C1": 1, "C2": 1, "C3": 1}, threads=nt, copy=copy)
        env.reset(seed=0)
        acts = np.random.default_rng(0).integers(0, 11, size=(16, ne, 2))
        CH = max(1, 20000 // ne)
        st = {"i": 0}

        def chunk():
            i = st["i"]
            for _ in range(CH):
                env.step(acts[i & 15])
                i += 1
            st["i"] = i

        rate, secs, rates = measure(chunk, CH * ne, args.seconds)
        print(json.dumps({
            "peer": "cqlarm-python",
            "config": f"ArmVectorEnv/num_envs={ne}/threads={nt}" + ("" if copy else "/copy=False"),
            "copy": copy,
            "env_steps_per_s": round(rate, 1),
            "rk4_steps_per_s": round(rate * RK4_PER_ENV_STEP, 1),
            "seconds_measured": round(secs, 3),
            "repeat_env_steps_per_s": [round(r, 1) for r in rates],
            "cqlarm_version": cqlarm.__version__,
            "num_envs": ne, "num_threads": nt,
            "loadavg_1m": round(os.getloadavg()[0], 2),
            "process_cpu_per_wall": measure.cpu_util,
        }), flush=True)
        env.close()


if __name__ == "__main__":
    main()
