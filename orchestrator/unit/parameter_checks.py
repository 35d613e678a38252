"""What the FMUs would refuse of a scenario's parameters taken together, found when the
scenario is read: the substep against the communication step (the substeps of one step stay
below :attr:`~hydrocosim.fmus.physics.parameters.Limits.substeps`) and the checks a block's
model makes when it is built (:func:`hydrocosim.fmus.interface.block_problem`: the elastic
waterway's grid and tank levels). The single values and their ranges are checked before, by
the scenario (``Scenario._parameter_ranges``)."""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from hydrocosim.fmus.interface import block_problem
from hydrocosim.fmus.physics.integrators import substeps


def blamed(problem: str, overrides: Mapping[str, Any]) -> str:
    """The field a problem is reported on: ``parameters.NAME`` of the first override it names
    (``z_max = -100 m``), else ``parameters``."""
    for name in overrides:
        if re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", problem):
            return f"parameters.{name}"
    return "parameters"


def parameter_problems(scenario: Any) -> tuple[str, str] | None:
    """(field, what was expected) for the first problem of the parameters together, or
    ``None``."""
    params = scenario.parameters
    substep = params.get("substep")
    step = scenario.coupling.step
    if isinstance(substep, float) and not isinstance(substep, bool):
        try:
            substeps(step, substep)
        except ValueError as exc:
            return "parameters.substep", f"{exc}; expected a substep of more than step/1e9"
    if scenario.fmus.waterway == "elastic":
        values = {**scenario.model_values(), **params}
        problem = block_problem("ElasticPenstockTurbine", values)
        if problem is not None:
            return blamed(problem, params), f"the elastic waterway: {problem}"
    return None
