"""`cqlarm.sweep(...)`: a sweep from a notebook or a script, run by the Rust core as
`cqlarm sweep` runs it (the same run directories, checkpoints and summary.csv), with a tqdm
progress bar. Ctrl-C (KeyboardInterrupt) stops it at the end of every learner's current
cycle, checkpointed: call again with `resume=True` to go on."""

from __future__ import annotations

from . import _cqlarm
from .results import load


def sweep(out, presets=None, plan=None, seeds=4, first_seed=0, scale="quick", set=None, resume=False, checkpoint_every=10, progress=True):
    """Runs presets (names, or "all") and/or the variants of a plan file (TOML) over `seeds`
    seeds from `first_seed`, at scale "quick" or "paper", with `set` overrides ({key: value},
    as `--set`), into directory `out`; returns `cqlarm.load(out)`."""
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
        _cqlarm.sweep(str(out), presets=list(presets or []), plan=None if plan is None else str(plan), seeds=int(seeds), first_seed=int(first_seed), scale=scale, sets=sets, resume=resume, checkpoint_every=int(checkpoint_every), progress=callback)
    finally:
        if bar is not None:
            bar.close()
    return load(out)
