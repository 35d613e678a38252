"""What a study varies: input names, their values on a scenario, designs (grids, Latin
hypercube samples) and run ids.

An input name is one of

* a model parameter of the catalogue (``T_w``, ``K_h``, ...) or an FMU parameter (``substep``):
  ``[parameters] NAME``;
* ``step`` or ``coupling.step``: the communication step [s]; ``end_time``: ``scenario.end_time``;
* ``law.K.time`` / ``law.K.opening``: point K (0-based; negative from the end, ``law.-1.time``
  is the closing time) of the guide-vane closure law;
* ``load.change``: the size of the first load change (its value minus the load before it,
  [pu]); ``load.time``: when it happens [s]; ``load.initial``: the load before it;
* any other scalar scenario field as ``section.field`` (``guarantee.head_rise_limit``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ScenarioError
from ..unit.scenario import Scenario, validate_scenario

ALIASES: dict[str, str] = {
    "step": "coupling.step",
    "end_time": "scenario.end_time",
}
"""Short input names for scenario fields."""
_LAW = re.compile(r"law\.(-?\d+)\.(time|opening)")
_LOAD = ("load.change", "load.time", "load.initial")
_SCALAR_SECTIONS = ("scenario", "coupling", "guarantee", "load", "output")


def canonical_name(name: str) -> str:
    """The canonical form of an input name (aliases resolved, ``parameters.`` dropped);
    :class:`ScenarioError` for an unknown name."""
    from hydrocosim.fmus.physics.parameters import catalogue

    from ..overrides import FMU_PARAMETERS

    name = name.strip()
    name = ALIASES.get(name, name)
    if name.startswith("parameters."):
        name = name.removeprefix("parameters.")
    if name in catalogue() or name in FMU_PARAMETERS:
        return name
    if _LAW.fullmatch(name) or name in _LOAD:
        return name
    section, _, key = name.partition(".")
    if section in _SCALAR_SECTIONS and key and "." not in key:
        fields = _section_fields(section)
        if key in fields:
            return name
    raise ScenarioError(
        "command line",
        name or "(empty)",
        "expected a model parameter (T_w, K_h, ...), step, end_time, law.K.time, "
        "law.K.opening, load.change, load.time, load.initial or a scalar scenario field "
        "section.field",
    )


def _section_fields(section: str) -> set[str]:
    field = Scenario.model_fields[section]
    model = field.annotation
    return set(getattr(model, "model_fields", {}))


def apply_inputs(
    scenario: Scenario, inputs: Mapping[str, float], name: str = "<study>"
) -> Scenario:
    """``scenario`` with the study inputs set (validated again: :class:`ScenarioError` naming
    ``name``, the input and what was expected)."""
    if not inputs:
        return scenario
    data = scenario.model_dump(exclude_unset=True)
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    for name_, value in inputs.items():
        key = canonical_name(name_)
        value = float(value)
        m = _LAW.fullmatch(key)
        if m:
            governor = dict(data.get("governor", {}))
            law = [list(p) for p in (governor.get("law") or [])]
            k = int(m.group(1))
            if not law or not -len(law) <= k < len(law):
                raise ScenarioError(
                    name,
                    key,
                    f"expected a point index of the closure law ({len(law)} points), got {k}",
                )
            law[k][0 if m.group(2) == "time" else 1] = value
            governor["law"] = law
            data["governor"] = governor
        elif key in _LOAD:
            load = dict(data.get("load", {}))
            changes = [dict(c) for c in load.get("changes", [])]
            if key == "load.initial":
                load["initial"] = value
            elif not changes:
                raise ScenarioError(name, key, "expected a scenario with a load change")
            elif key == "load.change":
                changes[0]["value"] = load.get("initial", 0.0) + value
            else:
                changes[0]["time"] = value
            load["changes"] = changes
            data["load"] = load
        elif "." in key:
            section, _, fieldname = key.partition(".")
            table = dict(data.get(section, {}))
            table[fieldname] = value
            data[section] = table
        else:
            params = dict(data.get("parameters", {}))
            params[key] = value
            data["parameters"] = params
    return validate_scenario(data, name)


def closing_time(scenario: Scenario) -> float | None:
    """The closure law's closing time [s], or ``None`` without a law."""
    if not scenario.is_closure_law:
        return None
    return scenario.governor.closure_law().closing_time()


@dataclass(frozen=True)
class Range:
    """One ``--vary`` entry: a name with a range [start, stop] and a count, or a list."""

    name: str
    """Canonical input name."""
    start: float | None = None
    """Lower end of the range."""
    stop: float | None = None
    """Upper end of the range."""
    count: int | None = None
    """Grid points over [start, stop] (``None``: a range for sampling)."""
    values: tuple[float, ...] = ()
    """Explicit values (instead of a range)."""

    def grid(self) -> list[float]:
        """The grid values."""
        if self.values:
            return list(self.values)
        assert self.start is not None and self.stop is not None and self.count is not None
        return [float(v) for v in np.linspace(self.start, self.stop, self.count)]

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready description."""
        out: dict[str, Any] = {"name": self.name}
        if self.values:
            out["values"] = list(self.values)
        else:
            out.update(start=self.start, stop=self.stop, count=self.count)
        return out


def parse_vary(text: str, *, sampling: bool = False) -> Range:
    """A ``--vary`` entry: ``NAME=START:STOP:N`` (a grid of N points), ``NAME=V1,V2,...``
    (values), or with ``sampling`` ``NAME=START:STOP`` (a range for Latin hypercube
    sampling); :class:`ScenarioError` naming ``--vary`` and what was expected."""
    name, sep, spec = text.partition("=")
    where = f"--vary {name.strip() or text}"
    if not sep or not name.strip():
        raise ScenarioError("command line", "--vary", f"expected NAME=START:STOP:N, got {text!r}")
    try:
        canon = canonical_name(name)
    except ScenarioError as exc:
        raise ScenarioError("command line", where, exc.expected) from None
    spec = spec.strip()
    try:
        if ":" in spec:
            parts = spec.split(":")
            if sampling:
                if len(parts) != 2:
                    raise ValueError("with --sample, expected NAME=START:STOP (no point count)")
                lo, hi = float(parts[0]), float(parts[1])
                _finite(lo, hi)
                if not lo < hi:
                    raise ValueError(f"expected START < STOP, got {lo} and {hi}")
                return Range(canon, lo, hi)
            if len(parts) != 3:
                raise ValueError("expected START:STOP:N")
            lo, hi, n = float(parts[0]), float(parts[1]), parts[2]
            _finite(lo, hi)
            if not n.strip().isdigit() or int(n) < 1:
                raise ValueError(f"expected a whole number N >= 1 of points, got {n!r}")
            if int(n) > 1 and lo == hi:
                raise ValueError(f"expected START != STOP for {n} points")
            return Range(canon, lo, hi, int(n))
        if sampling:
            raise ValueError("with --sample, expected NAME=START:STOP")
        values = tuple(float(v) for v in spec.split(",") if v.strip())
        if not values:
            raise ValueError("expected START:STOP:N or V1,V2,...")
        _finite(*values)
        return Range(canon, values=values)
    except ValueError as exc:
        msg = str(exc)
        if msg.startswith("could not convert"):
            msg = f"expected numbers in START:STOP:N or V1,V2,..., got {spec!r}"
        raise ScenarioError("command line", where, msg) from None


def _finite(*values: float) -> None:
    for v in values:
        if not math.isfinite(v):
            raise ValueError(f"expected finite numbers, got {v}")


def grid_design(ranges: Sequence[Range]) -> list[dict[str, float]]:
    """The full factorial grid (the last range varies fastest)."""
    names = [r.name for r in ranges]
    _unique(names)
    return [
        dict(zip(names, point, strict=True))
        for point in itertools.product(*(r.grid() for r in ranges))
    ]


def lhs_design(ranges: Sequence[Range], n: int, seed: int | None) -> list[dict[str, float]]:
    """``n`` points of a Latin hypercube over the ranges (scipy.stats.qmc), seeded."""
    from scipy.stats import qmc

    names = [r.name for r in ranges]
    _unique(names)
    for r in ranges:
        if r.start is None or r.stop is None:
            raise ScenarioError(
                "command line", f"--vary {r.name}", "with --sample, expected NAME=START:STOP"
            )
    sampler = qmc.LatinHypercube(d=len(ranges), seed=seed)
    unit = sampler.random(n)
    lo = [r.start for r in ranges]
    hi = [r.stop for r in ranges]
    points = qmc.scale(unit, lo, hi)
    return [{name: float(v) for name, v in zip(names, row, strict=True)} for row in points.tolist()]


def _unique(names: Sequence[str]) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise ScenarioError("command line", f"--vary {n}", "expected each name once")
        seen.add(n)


def parse_sample(text: str) -> int:
    """``lhs:N`` → N; :class:`ScenarioError` otherwise."""
    kind, _, n = text.partition(":")
    if kind.strip().lower() != "lhs" or not n.strip().isdigit() or int(n) < 1:
        raise ScenarioError("command line", "--sample", f"expected lhs:N (N >= 1), got {text!r}")
    return int(n)


def scenario_digest(scenario: Scenario) -> str:
    """SHA-256 (hex) of a scenario's content (every field, defaults included)."""
    text = json.dumps(scenario.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def run_id(base_digest: str, inputs: Mapping[str, float]) -> str:
    """The id of a run: a hash of the base scenario's digest and the inputs (names and
    values, exact to the bit), 16 hex digits. Equal inputs give equal ids, so a run is never
    done twice in a study."""
    canon = {k: float(v).hex() for k, v in sorted(inputs.items())}
    text = json.dumps({"base": base_digest, "inputs": canon}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
