"""`cqlarm.simulate(case)`: `cqlarm simulate`'s physics case from Python, the same code."""

from __future__ import annotations

import json
from typing import Any

from . import _cqlarm


def simulate(case: str | dict[str, Any], precision: str = "f64") -> list[dict[str, Any]]:
    """`cqlarm simulate` on a case (a dict or a JSON string): a list of dicts, one per control
    period, period 0 the initial state (the same code as the command)."""
    text = case if isinstance(case, str) else json.dumps(case)
    return [json.loads(line) for line in _cqlarm.simulate(text, precision)]
