"""`cqlarm.report(dirs)`: `cqlarm report` over run and sweep directories, then its results."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from . import _cqlarm
from .results import ReportResults, load


def report(dirs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]], out: str | os.PathLike[str] | None = None) -> ReportResults:
    """`cqlarm report` over run and sweep directories (one or a list), into `out` (default
    `<first dir>/report`); returns `cqlarm.load(out)`."""
    dirs = [dirs] if isinstance(dirs, (str, os.PathLike)) else list(dirs)
    out = Path(out) if out is not None else Path(dirs[0]) / "report"
    _cqlarm.report([str(d) for d in dirs], str(out))
    res = load(out)
    if not isinstance(res, ReportResults):
        raise RuntimeError(f"{out}: the report left no report directory")
    return res
