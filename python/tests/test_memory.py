"""Requests for more memory than there is raise MemoryError (naming what was asked and its
size), and the interpreter goes on: each case runs in a child process under an address-space
limit (`resource.setrlimit(RLIMIT_AS)`) a little above what the child already holds."""

import json
import re
import subprocess
import sys
import textwrap

import pytest

CHILD = textwrap.dedent(
    """
    import json, resource, sys
    import numpy as np
    import cqlarm

    def held():
        # The address space the process holds now, bytes.
        with open("/proc/self/status") as f:
            return next(int(l.split()[1]) << 10 for l in f if l.startswith("VmSize:"))

    def limited(headroom_mib, f):
        # f() with the soft limit `headroom_mib` above what is held now, then the limit off.
        _, hard = resource.getrlimit(resource.RLIMIT_AS)
        resource.setrlimit(resource.RLIMIT_AS, (held() + (headroom_mib << 20), hard))
        try:
            f()
            return {"error": None}
        except Exception as e:
            return {"error": type(e).__name__, "message": str(e)}
        finally:
            resource.setrlimit(resource.RLIMIT_AS, (hard, hard))

    case, run = sys.argv[1], sys.argv[2]
    out = {}
    if case == "envs":
        out["limited"] = limited(512, lambda: cqlarm.ArmVectorEnv(2**24, threads=1))
    elif case == "render":
        env = cqlarm.ArmVectorEnv(2, render_mode="rgb_array", render_width=2048, render_height=2048, threads=1)
        env.reset(seed=0)
        env.render([0, 1])
        out["limited"] = limited(512, lambda: env.render(np.zeros(800, dtype=int)))
    elif case == "state":
        # 2**18 envs: 5 MiB of lanes, about 100 MB of state as text.
        env = cqlarm.ArmVectorEnv(2**18, threads=1)
        env.reset(seed=0)
        out["limited"] = limited(32, lambda: env.get_state())
        out["fits"] = {"error": None} if len(env.get_state()) > 32 << 20 else {"error": "the state is smaller than the limit"}
    elif case == "sweep":
        # 2,000 learners of 8 MB tables: 16 GB, asked for before any file is written.
        import os, tempfile
        out_dir = os.path.join(tempfile.mkdtemp(), "big")
        out["limited"] = limited(512, lambda: cqlarm.sweep(out=out_dir, seeds=2000, progress=False))
        out["written"] = os.path.exists(out_dir)
    elif case == "act":
        learner = cqlarm.Learner.load(run)
        envs = cqlarm.ArmVectorEnv(1, task="C1", experiment=learner.experiment, threads=1)
        row, _ = envs.reset(seed=0)
        obs = np.ascontiguousarray(np.repeat(row, 4_000_000, axis=0))
        # 4e6 rows: 96 MB of actions and modules; the Q-values of every row at once would
        # be about 1 GB, so a call that held them would not fit in 256 MiB.
        out["fits"] = limited(256, lambda: learner.act(obs))
        out["limited"] = limited(32, lambda: learner.act(obs))
    # The interpreter goes on: an env still builds and steps.
    env = cqlarm.ArmVectorEnv(2, task="C1", threads=1)
    env.reset(seed=1)
    env.step(np.zeros((2, 2), dtype=np.int64))
    out["after"] = "ok"
    print(json.dumps(out))
    """
)


def child(case: str, run: str = "") -> dict:
    done = subprocess.run([sys.executable, "-c", CHILD, case, run], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"the child died (exit {done.returncode}): {done.stderr[-2000:]}"
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "case, message",
    [
        # 2**24 envs, the documented maximum: about 2 GiB of lanes and 3 GiB of arrays.
        ("envs", r"cannot allocate \d+\.\d GiB \(\d+ bytes\) for (16777216 envs|the output arrays of 16777216 envs)"),
        # 800 frames of 2048 × 2048 × 3 bytes: 9.4 GiB.
        ("render", r"cannot allocate 9\.4 GiB \(10066329600 bytes\) for 800 frames of 2048 × 2048 pixels"),
        # get_state of 2**18 envs under 32 MiB more than the child holds: its JSON does not fit.
        ("state", r"cannot allocate \d+\.\d MiB \(\d+ bytes\) for the state of 262144 envs"),
        # A quick sweep of 2,000 learners: 14.8 GiB of tables.
        ("sweep", r"cannot allocate 14\.8 GiB \(15927168000 bytes\) for the tables of 2000 learners"),
    ],
)
def test_a_request_beyond_the_memory_raises_memory_error(case, message):
    out = child(case)
    assert out["limited"]["error"] == "MemoryError", out
    assert "\n" not in out["limited"]["message"]
    assert re.fullmatch(message, out["limited"]["message"]), out["limited"]["message"]
    assert out.get("written") is not True, "the sweep wrote its directory before it asked for the memory"
    assert out["after"] == "ok"


def test_act_holds_a_block_of_rows_not_the_batch(run):
    """Property: 4e6 observation rows act within 256 MiB beyond the rows themselves (the
    outputs are 96 MB), and within 32 MiB raise MemoryError naming the outputs."""
    out = child("act", str(run))
    assert out["fits"] == {"error": None}, out
    assert out["limited"]["error"] == "MemoryError", out
    assert out["limited"]["message"].startswith("cannot allocate ") and out["limited"]["message"].endswith(
        "for the actions of 4000000 observation rows"
    ), out
    assert out["after"] == "ok"
