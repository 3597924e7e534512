"""`cqlarm.load(dir)`: a run's, a sweep's or a report's files as pandas DataFrames, numpy
arrays and dicts, as a `RunResults`, `SweepResults` or `ReportResults` (the type `Results` is
any of the three). It reads what the Rust commands wrote; nothing is
recomputed.

- a run directory (`cqlarm train`, or one learner of a sweep): `manifest`, `metrics`
  (metrics.csv, a row per cycle), `summary` (summary.json, once finished);
- a sweep directory: `manifest`, `summary` (summary.csv, a row per learner), `sessions`
  (sessions.jsonl), `runs` ({run directory name: RunResults}), `metrics` (every learner's
  metrics.csv in one DataFrame, with `variant` and `seed` columns);
- a report directory (`cqlarm report`, or its `data/`): `tidy`, `per_seed` (DataFrames),
  `arrays` ({file stem: ndarray} of every .npy), `text` (report.md).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Union

import numpy as np
import numpy.typing as npt
import pandas as pd


class _Shown:
    """The repr every kind shares: its kind, path and the sizes of what it holds."""

    kind: str
    path: Path

    def __repr__(self) -> str:
        parts = [f"{self.kind} {self.path}"]
        for name in ("summary", "metrics", "tidy", "per_seed"):
            v = getattr(self, name, None)
            if isinstance(v, pd.DataFrame):
                parts.append(f"{name}: {len(v)} rows")
        for name in ("runs", "arrays"):
            v = getattr(self, name, None)
            if v:
                parts.append(f"{name}: {len(v)}")
        return f"Results({', '.join(parts)})"


@dataclass(repr=False)
class RunResults(_Shown):
    """A run directory: its manifest, metrics.csv (a row per cycle) and, once finished, its
    summary.json (None before)."""

    path: Path
    manifest: dict[str, Any]
    metrics: pd.DataFrame
    summary: dict[str, Any] | None
    kind: str = "run"


@dataclass(repr=False)
class SweepResults(_Shown):
    """A sweep directory: its manifest, summary.csv (a row per learner; empty before the sweep
    finishes), sessions.jsonl, its runs ({directory: RunResults}) and every learner's metrics
    in one DataFrame (with `variant` and `seed` columns; empty before any cycle)."""

    path: Path
    manifest: dict[str, Any]
    summary: pd.DataFrame
    sessions: list[dict[str, Any]]
    runs: dict[str, RunResults]
    metrics: pd.DataFrame
    kind: str = "sweep"


@dataclass(repr=False)
class ReportResults(_Shown):
    """A report directory (`cqlarm report`, or its `data/`): tidy.csv and per_seed.csv, every
    .npy of `data/` by file stem, and report.md's text."""

    path: Path
    tidy: pd.DataFrame
    per_seed: pd.DataFrame
    arrays: dict[str, npt.NDArray[Any]]
    text: str
    kind: str = "report"


Results = Union[RunResults, SweepResults, ReportResults]
"""What `load` returns: one of the three, told apart by `kind` (or isinstance)."""


def _json(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text()) if path.is_file() else {}


def _run(path: Path) -> RunResults:
    manifest = _json(path / "manifest.json")
    summary = _json(path / "summary.json") or None
    return RunResults(path, manifest=manifest, metrics=pd.read_csv(path / "metrics.csv"), summary=summary)


def _report(path: Path) -> ReportResults:
    data = path / "data" if (path / "data").is_dir() else path
    arrays = {p.stem: np.load(p) for p in sorted(data.glob("*.npy"))}
    text_file = path / "report.md"
    return ReportResults(
        path,
        tidy=pd.read_csv(data / "tidy.csv"),
        per_seed=pd.read_csv(data / "per_seed.csv"),
        arrays=arrays,
        text=text_file.read_text() if text_file.is_file() else "",
    )


def load(path: str | os.PathLike[str]) -> Results:
    """The results in directory `path`: a run, a sweep or a report (see the module's doc)."""
    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"{path}: no such directory")
    if (path / "tidy.csv").is_file() or (path / "data" / "tidy.csv").is_file():
        return _report(path)
    if (path / "metrics.csv").is_file() and (path / "manifest.json").is_file():
        return _run(path)
    if (path / "manifest.json").is_file() and "plan" in _json(path / "manifest.json"):
        return _sweep(path)
    raise ValueError(f"{path}: not a run, sweep or report directory (no manifest.json with metrics.csv, sweep manifest, or tidy.csv)")


def _sweep(path: Path) -> SweepResults:
    summary = pd.read_csv(path / "summary.csv") if (path / "summary.csv").is_file() else pd.DataFrame()
    sessions_file = path / "sessions.jsonl"
    sessions = [json.loads(line) for line in sessions_file.read_text().splitlines() if line.strip()] if sessions_file.is_file() else []
    runs: dict[str, RunResults] = {}
    frames = []
    for run_dir in sorted(p.parent for p in path.glob("**/metrics.csv")):
        run = _run(run_dir)
        runs[str(run_dir.relative_to(path))] = run
        m = run.metrics.copy()
        m.insert(0, "seed", run.manifest.get("seed"))
        m.insert(0, "variant", run.manifest.get("experiment", {}).get("variant"))
        frames.append(m)
    metrics = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return SweepResults(path, manifest=_json(path / "manifest.json"), summary=summary, sessions=sessions, runs=runs, metrics=metrics)
