#!/usr/bin/env python3
"""Cross-check `cqlarm simulate` (f64) against gymnasium's Acrobot equations.

gymnasium's `AcrobotEnv._dsdt` (the "book" dynamics) gives the accelerations of the
two-link arm with a torque on joint 2 only. cqlarm actuates both joints; since the torque
enters linearly, the accelerations with a torque τ1 on joint 1 as well are
_dsdt(s, τ2) + M(θ2)⁻¹ [τ1, 0]. This script integrates that, with the PD servo recomputed
in every RK4 stage (SPEC §1.3), and compares with `cqlarm simulate` on random cases.
gymnasium hard-codes g = 9.8 and one moment of inertia for both links, so the cases do too.

  VENV=/tmp/peers-venv bash experiments/peers/run_all.sh   # INSTALL_ONLY=1 to just install
  /tmp/peers-venv/bin/python experiments/physics_crosscheck/crosscheck.py target/release/cqlarm
"""
import json
import subprocess
import sys
import tempfile

import numpy as np
from gymnasium.envs.classic_control.acrobot import AcrobotEnv

ACTIONS = [-0.4, -0.2, -0.1, -0.05, -0.025, 0.0, 0.025, 0.05, 0.1, 0.2, 0.4]


def gym_arm():
    env = AcrobotEnv()
    env.LINK_LENGTH_1 = env.LINK_LENGTH_2 = 0.5
    env.LINK_MASS_1 = env.LINK_MASS_2 = 1.0
    env.LINK_COM_POS_1 = env.LINK_COM_POS_2 = 0.25
    env.LINK_MOI = 1.0 * 0.5**2 / 12.0
    return env


def accel(env, th1, th2, dth1, dth2, tau1, tau2):
    """gymnasium's _dsdt (torque tau2 on joint 2) plus M^-1 [tau1, 0]."""
    _, _, dd1, dd2, _ = env._dsdt(np.array([th1, th2, dth1, dth2, tau2]))
    m1, m2, l1, lc1, lc2, i = (env.LINK_MASS_1, env.LINK_MASS_2, env.LINK_LENGTH_1,
                               env.LINK_COM_POS_1, env.LINK_COM_POS_2, env.LINK_MOI)
    d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(th2)) + 2 * i
    d2 = m2 * (lc2**2 + l1 * lc2 * np.cos(th2)) + i
    d3 = m2 * lc2**2 + i
    det = d1 * d3 - d2 * d2
    return dd1 + d3 * tau1 / det, dd2 - d2 * tau1 / det


def period(env, z, cmd, k1, k2, h=0.002, n=25):
    """One control period; z = [θ1, θ̇1, θ2, θ̇2] (cqlarm's order)."""
    ref = (z[0] + cmd[0], z[2] + cmd[1])

    def f(z):
        tau1 = k1[0] * (ref[0] - z[0]) - k2[0] * z[1]
        tau2 = k1[1] * (ref[1] - z[2]) - k2[1] * z[3]
        dd1, dd2 = accel(env, z[0], z[2], z[1], z[3], tau1, tau2)
        return np.array([z[1], dd1, z[3], dd2])

    z = np.array(z, dtype=float)
    for _ in range(n):
        a = f(z)
        b = f(z + h / 2 * a)
        c = f(z + h / 2 * b)
        d = f(z + h * c)
        z = z + h / 6 * (a + 2 * b + 2 * c + d)
    return z


def main():
    binary = sys.argv[1]
    rng = np.random.default_rng(7)
    env = gym_arm()
    worst = 0.0
    cases = 0
    for k1, k2 in [([80.0, 15.0], [8.0, 1.5]), ([0.0, 15.0], [0.0, 1.5]), ([0.0, 0.0], [0.0, 0.0])]:
        for _ in range(20):
            z0 = [rng.uniform(0.8, 5.4), rng.uniform(-2, 2), rng.uniform(-2.3, 2.3), rng.uniform(-2, 2)]
            cmds = [[float(rng.choice(ACTIONS)), float(rng.choice(ACTIONS))] for _ in range(40)]
            case = {"arm": {"g": 9.8, "k1": k1, "k2": k2}, "initial": z0, "commands": cmds}
            with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
                json.dump(case, f)
                f.flush()
                out = subprocess.run([binary, "simulate", "--case", f.name], capture_output=True, text=True, check=True)
            lines = [json.loads(l) for l in out.stdout.splitlines()]
            z = np.array(z0)
            for k, cmd in enumerate(cmds):
                z = period(env, z, cmd, k1, k2)
                got = np.array(lines[k + 1]["state"])
                worst = max(worst, float(np.max(np.abs(got - z))))
            cases += 1
    print(json.dumps({"cases": cases, "periods_each": 40, "worst_abs_diff": worst}))
    assert worst < 1e-9, worst


if __name__ == "__main__":
    main()
