"""A bolt plugin: ``{name: tour, plugin: tour, visit: [red, blue, end]}`` — visit cells in order, no English.

>>> from rbplatform.bolt_specs import BoltContext
>>> bolt = tour({"name": "tour", "visit": ["red", "end"]}, BoltContext("corridor"))
>>> bolt.rules[0].formula
'F(at_red & F at_end)'
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rbplatform.bolt_specs import BoltContext
from rbplatform.bolts import Bolt
from rbplatform.errors import BoltError
from rbplatform.logic import parse

KEYS = {"name", "visit", "reward", "reward_mode", "violation", "terminate_on_violation", "shaping_base"}


def tour(spec: Mapping[str, Any], context: BoltContext) -> Bolt:
    """One rule: the cells of ``visit`` (colours, or ``end``) reached in that order."""
    unknown = sorted(set(spec) - KEYS)
    if unknown:
        raise BoltError(f"unknown keys {unknown} (the tour plugin reads {sorted(KEYS)})")
    stops = spec.get("visit")
    if not isinstance(stops, list) or not stops or not all(isinstance(s, str) for s in stops):
        raise BoltError(f"visit must be a non-empty list of cells (colours or 'end'), got {stops!r}")
    formula = f"at_{stops[-1]}"
    for stop in reversed(stops[:-1]):
        formula = f"at_{stop} & F({formula})"
    options = {k: spec[k] for k in ("violation", "terminate_on_violation", "shaping_base") if k in spec}
    return Bolt(
        [(parse(f"F({formula})"), spec.get("reward", 1.0))],
        fluents=context.fluents,
        mode=spec.get("reward_mode", "terminal"),
        gamma=context.gamma,
        name=spec.get("name", "tour"),
        **options,
    )
