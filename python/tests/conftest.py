import os
import shutil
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
