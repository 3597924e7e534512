"""`cqlarm.load(dir)`: a run's, a sweep's or a report's files as pandas DataFrames, numpy
arrays and dicts, in a `Results` object. It reads what the Rust commands wrote; nothing is
recomputed.

- a run directory (`cqlarm train`, or one learner of a sweep): `manifest`, `metrics`
  (metrics.csv, a row per cycle), `summary` (summary.json, once finished);
- a sweep directory: `manifest`, `summary` (summary.csv, a row per learner), `sessions`
  (sessions.jsonl), `runs` ({run directory name: Results}), `metrics` (every learner's
  metrics.csv in one DataFrame, with `variant` and `seed` columns);
- a report directory (`cqlarm report`, or its `data/`): `tidy`, `per_seed` (DataFrames),
  `arrays` ({file stem: ndarray} of every .npy), `text` (report.md).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd


@dataclass
class Results:
    kind: str
    path: Path
    manifest: dict = field(default_factory=dict)
    summary: object = None
    metrics: pd.DataFrame | None = None
    sessions: list = field(default_factory=list)
    runs: dict = field(default_factory=dict)
    tidy: pd.DataFrame | None = None
    per_seed: pd.DataFrame | None = None
    arrays: dict = field(default_factory=dict)
    text: str = ""

    def __repr__(self):
        parts = [f"{self.kind} {self.path}"]
        for name in ("summary", "metrics", "tidy", "per_seed"):
            v = getattr(self, name)
            if isinstance(v, pd.DataFrame):
                parts.append(f"{name}: {len(v)} rows")
        if self.runs:
            parts.append(f"runs: {len(self.runs)}")
        if self.arrays:
            parts.append(f"arrays: {len(self.arrays)}")
        return f"Results({', '.join(parts)})"


def _json(path: Path):
    return json.loads(path.read_text()) if path.is_file() else {}


def _run(path: Path) -> Results:
    manifest = _json(path / "manifest.json")
    summary = _json(path / "summary.json") or None
    return Results("run", path, manifest=manifest, summary=summary, metrics=pd.read_csv(path / "metrics.csv"))


def _report(path: Path) -> Results:
    data = path / "data" if (path / "data").is_dir() else path
    arrays = {p.stem: np.load(p) for p in sorted(data.glob("*.npy"))}
    text_file = path / "report.md"
    return Results(
        "report",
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
        res = Results("sweep", path, manifest=_json(path / "manifest.json"))
        if (path / "summary.csv").is_file():
            res.summary = pd.read_csv(path / "summary.csv")
        sessions = path / "sessions.jsonl"
        if sessions.is_file():
            res.sessions = [json.loads(line) for line in sessions.read_text().splitlines() if line.strip()]
        frames = []
        for run_dir in sorted(p.parent for p in path.glob("**/metrics.csv")):
            run = _run(run_dir)
            res.runs[str(run_dir.relative_to(path))] = run
            m = run.metrics.copy()
            m.insert(0, "seed", run.manifest.get("seed"))
            m.insert(0, "variant", run.manifest.get("experiment", {}).get("variant"))
            frames.append(m)
        if frames:
            res.metrics = pd.concat(frames, ignore_index=True)
        return res
    raise ValueError(f"{path}: not a run, sweep or report directory (no manifest.json with metrics.csv, sweep manifest, or tidy.csv)")
