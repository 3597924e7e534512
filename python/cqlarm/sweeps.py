"""`cqlarm.sweep(...)`: a sweep from a notebook or a script, run by the Rust core as
`cqlarm sweep` runs it (the same run directories, checkpoints and summary.csv), with a tqdm
progress bar. Ctrl-C (KeyboardInterrupt) stops it at the end of every learner's current
cycle, checkpointed: call again with `resume=True` to go on."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

from . import _args, _cqlarm
from .results import SweepResults, load

# The CLI's bar: learner-cycles done of the total, the rates of this call, the ETA.
_BAR = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} learner-cycles [{elapsed}<{remaining}{postfix}]"


def _progress_bar() -> Any:
    """tqdm's notebook bar where ipywidgets is installed (`pip install cqlarm[notebook]`), its
    text bar otherwise: `tqdm.auto` would warn in a notebook without ipywidgets."""
    try:
        import ipywidgets  # noqa: F401
    except ImportError:
        from tqdm.std import tqdm

        return tqdm
    from tqdm.auto import tqdm

    return tqdm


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
) -> SweepResults:
    """Runs presets (names, or "all") and/or the variants of a plan file (TOML) over `seeds`
    seeds from `first_seed`, at scale "quick" or "paper", with `set` overrides ({key: value},
    as `--set`), into directory `out`; returns `cqlarm.load(out)`. `threads`: the sweep's
    threads (default every core); `shard="i/n"`: only shard i of n, as `cqlarm sweep --shard`."""
    seeds = _args.integer("seeds", seeds, 1, 2**64, "2**64")
    first_seed = _args.integer("first_seed", first_seed, 0, 2**64, "2**64")
    checkpoint_every = _args.integer("checkpoint_every", checkpoint_every, 1, 2**32, "2**32")
    threads = None if threads is None else _args.integer("threads", threads, 1)
    resume, progress = _args.boolean("resume", resume), _args.boolean("progress", progress)
    for name, value in [("scale", scale), ("shard", shard)]:
        if value is not None and not isinstance(value, str) or value is None and name == "scale":
            raise TypeError(f"{name} must be a string, got {value!r}")
    if presets is not None and not isinstance(presets, str) and not (isinstance(presets, (list, tuple)) and all(isinstance(p, str) for p in presets)):
        raise TypeError(f"presets must be a name or a list of names, got {presets!r}")
    if plan is not None and not isinstance(plan, (str, os.PathLike)):
        raise TypeError(f"plan must be a path, got {plan!r}")
    if set is not None and not isinstance(set, Mapping):
        raise TypeError(f"set must be a dict {{parameter: value}}, got {set!r}")
    if isinstance(presets, str):
        presets = [presets]
    sets = [f"{k}={v}" for k, v in (set or {}).items()]
    bar = None
    callback = None
    if progress:
        tqdm = _progress_bar()

        def callback(done: int, total: int, steps_per_s: float, cycles_per_s: float) -> None:
            nonlocal bar
            rates = f"{steps_per_s / 1e3:.0f}k agent steps/s, {cycles_per_s:.2f} learner-cycles/s"
            if bar is None:
                if resume and done in (0, total) and cycles_per_s == 0:
                    # A resumed sweep's count of earlier cycles comes with its first report
                    # (the rates are 0 before it); one that is already done draws no bar.
                    return
                # `initial`: a resumed sweep's earlier cycles are done, not this call's work.
                bar = tqdm(total=total, initial=0 if done == total else done, unit="learner-cycle", desc="sweep", bar_format=_BAR, postfix=rates)
            bar.set_postfix_str(rates, refresh=False)
            if done < total:
                bar.update(done - bar.n)  # redraws at most every 0.1 s
            else:
                bar.n = done  # drawn once, by close()

    try:
        _cqlarm.sweep(str(out), presets=list(presets or []), plan=None if plan is None else str(plan), seeds=seeds, first_seed=first_seed, scale=scale, sets=sets, resume=resume, checkpoint_every=checkpoint_every, progress=callback, threads=threads, shard=shard)
    finally:
        if bar is not None:
            bar.close()
    res = load(out)
    if not isinstance(res, SweepResults):
        raise RuntimeError(f"{out}: the sweep left no sweep directory")
    return res
