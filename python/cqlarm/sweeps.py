"""`cqlarm.sweep(...)`: a sweep from a notebook or a script, run by the Rust core as
`cqlarm sweep` runs it (the same run directories, checkpoints and summary.csv), with a tqdm
progress bar. Ctrl-C (KeyboardInterrupt) stops it at the end of every learner's current
cycle, checkpointed: call again with `resume=True` to go on."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

from . import _cqlarm
from .results import Results, load


def sweep(
    out: str | os.PathLike[str],
    presets: str | Sequence[str] | None = None,
    plan: str | os.PathLike[str] | None = None,
    seeds: int = 4,
    first_seed: int = 0,
    scale: str = "quick",
    set: Mapping[str, Any] | None = None,
    resume: bool = False,
    checkpoint_every: int = 10,
    progress: bool = True,
    threads: int | None = None,
    shard: str | None = None,
) -> Results:
    """Runs presets (names, or "all") and/or the variants of a plan file (TOML) over `seeds`
    seeds from `first_seed`, at scale "quick" or "paper", with `set` overrides ({key: value},
    as `--set`), into directory `out`; returns `cqlarm.load(out)`. `threads`: the sweep's
    threads (default every core); `shard="i/n"`: only shard i of n, as `cqlarm sweep --shard`."""
    if isinstance(presets, str):
        presets = [presets]
    sets = [f"{k}={v}" for k, v in (set or {}).items()]
    bar = None
    callback = None
    if progress:
        from tqdm.auto import tqdm

        def callback(done, total, rate):
            nonlocal bar
            if bar is None:
                bar = tqdm(total=total, unit="learner-cycle", desc="sweep")
            bar.n = done
            bar.set_postfix_str(f"{rate / 1e3:.0f}k agent steps/s", refresh=False)
            bar.refresh()

    try:
        _cqlarm.sweep(str(out), presets=list(presets or []), plan=None if plan is None else str(plan), seeds=int(seeds), first_seed=int(first_seed), scale=scale, sets=sets, resume=resume, checkpoint_every=int(checkpoint_every), progress=callback, threads=None if threads is None else int(threads), shard=shard)
    finally:
        if bar is not None:
            bar.close()
    return load(out)
