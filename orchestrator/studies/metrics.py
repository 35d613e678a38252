"""What a study keeps of each run: the ``--json`` record's keys, the guarantee margins and any
other summary key asked for, with a fixed column type each."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..unit.summary import RECORD_KEYS

MARGIN_KEYS = ("speed_rise", "head_rise", "speed_rise_margin", "head_rise_margin")
"""Guarantee rises (fractions of rated) and margins ``limit − rise`` (positive: within the
guarantee, unrounded) of closure-law runs."""

STRING_KEYS = frozenset({"case", "parameter_set", "scenario", "error", "end_reason", "formulation"})
"""Summary keys whose values are text."""
TEXT_SUFFIXES = ("_note", "_reason", "_standard", "_grade", "_times")
"""Summary keys ending so are text (lists, e.g. ``critical_passage_times``, as JSON)."""
BOOL_KEYS = frozenset({"complete", "guarantee_pass", "guarantee_pass_strict"})
"""Summary keys whose values are true/false."""


def default_metrics() -> tuple[str, ...]:
    """Every key of the ``--json`` record (``scenario`` and ``error`` are columns of their
    own) and the guarantee rises and margins."""
    return (*RECORD_KEYS, *MARGIN_KEYS)


def known_metrics(scenario: Any) -> list[str]:
    """Every metric a run of ``scenario`` gives: the keys of its summary (found by summarising
    a run that stays at its start, so nothing is run) and the guarantee margins."""
    import warnings

    import numpy as np
    import pandas as pd

    from ..unit.interface import UNIT_INTERFACE
    from ..unit.summary import summarize

    t = np.linspace(0.0, scenario.scenario.end_time, 5)
    start = 1.0 if scenario.scenario.formulation == "per-unit" else 0.0
    data: dict[str, Any] = {"time": t}
    for block, variables in UNIT_INTERFACE.items():
        for name, (causality, _unit) in variables.items():
            if causality == "output":
                data[f"{block}.{name}"] = np.full(t.size, start)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        keys = list(summarize(pd.DataFrame(data), scenario, True, None, None, None))
    return [*keys, *(k for k in MARGIN_KEYS if k not in keys)]


def check_metrics(
    keys: Sequence[str], scenario: Any, option: str = "--metric", numeric: bool = False
) -> None:
    """Refuse (:class:`ScenarioError`, exit 2, before anything runs) a key no run of
    ``scenario`` gives, naming the closest known one; with ``numeric``, a key whose values are
    not numbers (an objective or a constraint)."""
    import difflib

    from ..errors import ScenarioError

    known = known_metrics(scenario)
    for key in keys:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise ScenarioError(
                "command line",
                option,
                f"expected a key of a run's summary (summary.json){hint}, got {key!r}",
            )
        if numeric and metric_type(key) != "float64":
            raise ScenarioError(
                "command line", option, f"expected a numeric summary key, got {key!r} (text)"
            )


def metric_type(key: str) -> str:
    """Column type of a metric: ``string``, ``bool`` or ``float64``."""
    if key in STRING_KEYS or key.endswith(TEXT_SUFFIXES):
        return "string"
    if key in BOOL_KEYS or key.startswith("guarantee_pass"):
        return "bool"
    return "float64"


def margins(summary: Mapping[str, Any]) -> dict[str, float | None]:
    """Guarantee margins ``limit − rise`` of a summary (``None`` where not judged)."""
    out: dict[str, float | None] = {}
    for key in ("speed", "head"):
        rise, limit = summary.get(f"{key}_rise"), summary.get(f"{key}_rise_limit")
        out[f"{key}_rise_margin"] = (
            float(limit) - float(rise) if rise is not None and limit is not None else None
        )
    return out


def collect(summary: Mapping[str, Any], keys: Sequence[str]) -> dict[str, Any]:
    """The metrics ``keys`` of a run summary, typed as :func:`metric_type` says (absent or
    non-finite values are ``None``)."""
    values = dict(summary)
    values.update(margins(summary))
    out: dict[str, Any] = {}
    for key in keys:
        out[key] = coerce(values.get(key), metric_type(key))
    return out


def coerce(value: Any, kind: str) -> Any:
    """``value`` as a column of type ``kind`` (``None`` stays ``None``)."""
    if value is None:
        return None
    if kind == "string":
        return value if isinstance(value, str) else json.dumps(value)
    if kind == "bool":
        return bool(value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None
