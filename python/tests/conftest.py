import os
import shutil
import subprocess
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def cli():
    """The `cqlarm` command-line binary: $CQLARM_BIN, else the workspace's release build. CI
    sets CQLARM_REQUIRE_CLI=1, so that a missing binary fails rather than skips."""
    found = os.environ.get("CQLARM_BIN") or next(
        (str(p) for p in [Path(__file__).resolve().parents[2] / "target" / "release" / "cqlarm"] if p.is_file()),
        shutil.which("cqlarm"),
    )
    if not found:
        if os.environ.get("CQLARM_REQUIRE_CLI") == "1":
            pytest.fail("no cqlarm binary (build it with cargo build --release, or set CQLARM_BIN)")
        pytest.skip("no cqlarm binary")
    return found


@pytest.fixture(scope="session")
def run(cli, tmp_path_factory):
    """A quick learner (seed 5, 30 + 6 cycles of 1,000 trials, 40 held-out starts) that
    succeeds on part of its starts (greedy T1 0.775, C1 0.55)."""
    out = tmp_path_factory.mktemp("learner") / "run"
    args = [cli, "train", "--seed", "5", "--scale", "quick", "--trials-per-cycle", "1000"]
    args += ["--cycles-elemental", "30", "--cycles-composite", "6", "--eval-starts", "40", "--quiet", "--out", str(out)]
    subprocess.run(args, check=True, capture_output=True)
    return out
