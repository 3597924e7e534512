"""Checks of the Python face's scalar arguments: the type and range a parameter takes, or a
TypeError or ValueError naming it. Nothing is coerced: a float, a string or a bool where an
int is wanted is refused, not truncated, and only a bool is a bool (numpy's rules for
`np.zeros(2.5)`, not Python's `int()`)."""

from typing import Any

import numpy as np


def integer(name: str, value: Any, low: int = 0, high: int | None = None, high_text: str | None = None) -> int:
    """`value` as an int in [low, high) (no upper bound where `high` is None)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {value!r}")
    v = int(value)
    if v < low or (high is not None and v >= high):
        bound = f"in [{low}, {high_text or high})" if high is not None else f"at least {low}"
        raise ValueError(f"{name} must be {bound}, got {v}")
    return v


def boolean(name: str, value: Any) -> bool:
    """`value` as a bool: True, False or a numpy bool."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a bool, got {value!r}")
    return bool(value)


def ids(name: str, value: Any, n: int) -> list[int]:
    """`value` (an int or a sequence or array of ints) as a list of ints in [0, n); bools and
    floats are refused."""
    a = np.atleast_1d(np.asarray(value))
    exact = a.dtype == object and all(isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in a.flat)
    if a.size and a.dtype.kind not in "iu" and not exact:
        raise TypeError(f"{name} must be ints, got {value!r}")
    if a.ndim != 1:
        raise ValueError(f"{name} must be an int or a 1-d sequence of ints, got shape {a.shape}")
    out = [int(i) for i in a]
    bad = next((i for i in out if not 0 <= i < n), None)
    if bad is not None:
        raise ValueError(f"{name}: env id {bad} out of range 0..{n}")
    return out


def number(name: str, value: Any, low: float = 0.0) -> float:
    """`value` as a finite float of at least `low`: an int or a float (not a bool, not a
    string)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not (np.isfinite(v) and v >= low):
        raise ValueError(f"{name} must be a finite number of at least {low:g}, got {v}")
    return v


def choice(name: str, value: Any, names: dict[str, Any]) -> Any:
    """The member `names[value]`, or a ValueError listing the names."""
    if isinstance(value, str) and value in names:
        return names[value]
    raise ValueError(f"{name} must be one of {', '.join(map(repr, names))}, got {value!r}")
