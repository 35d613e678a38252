"""Monolithic reference: the scenario's coupled model as one ODE, solved by scipy ``solve_ivp``
(DOP853, tight tolerances, dense output), from the same physics functions the FMUs use.

The result has the co-simulation's format: ``time`` and ``<Block>.<variable>`` columns.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hydrocosim.fmus.physics.coupled import CoupledSystem, MonolithicSolution, integrate_monolithic
from hydrocosim.fmus.physics.parameters import ParameterError, catalogue, parameter_values

from ..errors import ScenarioError
from .scenario import Scenario

#: Solver settings of the reference (docs/model.md, Numerical properties: agrees with DOP853 at
#: rtol 1e-12 to 1.4e-15 m).
REFERENCE_OPTIONS: dict[str, float | str] = {
    "rtol": 1e-10,
    "atol": 1e-13,
    "max_step": 0.01,
    "method": "DOP853",
}


CHARACTERISTIC_METHOD = "LSODA"
"""The reference's solver with the characteristic turbine (stiff where the vanes close)."""


def coupled_system(scenario: Scenario, scenario_file: Path | str = "") -> CoupledSystem:
    """The scenario's unit as a :class:`CoupledSystem`.

    The reference has the paper's rigid water column only: a scenario with the elastic
    waterway is refused (:class:`ScenarioError` on ``fmus.waterway``), never solved rigid.
    """
    if scenario.fmus.waterway != "rigid":
        raise ScenarioError(
            str(scenario_file),
            "fmus.waterway",
            f"the monolithic reference has the rigid water column only (run --monolithic, "
            f"hydrocosim steps), got {scenario.fmus.waterway!r}; run the elastic penstock as "
            f"a co-simulation",
        )
    cat = catalogue()
    overrides = {n: float(v) for n, v in scenario.parameters.items() if n in cat}
    unknown = [n for n in scenario.parameters if n not in cat and n != "start_on_rated_orbit"]
    if unknown:
        raise ScenarioError(
            str(scenario_file),
            f"parameters.{unknown[0]}",
            "expected a model parameter of the catalogue for the monolithic reference",
        )
    try:
        values = parameter_values(scenario.scenario.parameter_set, overrides)
    except ParameterError as exc:
        raise ScenarioError(str(scenario_file), "parameters", str(exc)) from None
    schedule = scenario.load.schedule()
    breakpoints = schedule.breakpoints()
    law = scenario.governor.closure_law() if scenario.is_closure_law else None
    start = bool(scenario.parameters.get("start_on_rated_orbit", True))
    table = None
    if scenario.fmus.turbine == "characteristic":
        from hydrocosim.fmus.physics.suter_file import parse_table

        from .characteristic import characteristic_text

        file = Path(scenario_file) if scenario_file else None
        table = parse_table(characteristic_text(scenario, file))
    return CoupledSystem(
        values,
        scenario.scenario.formulation,
        scenario.governor.mode,
        law,
        schedule.value,
        breakpoints,
        start,
        table,
    )


def reference_solution(
    scenario: Scenario, scenario_file: Path | str = "", **options: float | str
) -> MonolithicSolution:
    """Dense monolithic solution of the scenario over [0, end_time].

    With the characteristic turbine the water column is stiff where the vanes close (its
    stiffness grows as 1/Y), so the reference takes LSODA (which switches to BDF there) in
    place of DOP853 unless ``method`` is given.
    """
    system = coupled_system(scenario, scenario_file)
    settings: dict[str, Any] = {**REFERENCE_OPTIONS, **options}
    if system.characteristic is not None and "method" not in options:
        settings["method"] = CHARACTERISTIC_METHOD
    return integrate_monolithic(
        system,
        scenario.scenario.end_time,
        stop_at_standstill=scenario.stops_at_standstill,
        **settings,
    )


def output_times(scenario: Scenario) -> np.ndarray:
    """The co-simulation's output grid: t_k = k * interval (never accumulated)."""
    interval = scenario.coupling.step * scenario.output_steps
    n = round(scenario.scenario.end_time / interval)
    return np.arange(n + 1) * interval


def monolithic_frame(
    scenario: Scenario, scenario_file: Path | str = "", times: np.ndarray | None = None
) -> pd.DataFrame:
    """Results of the monolithic reference on ``times`` (default: the scenario's output grid),
    with the co-simulation's columns (restricted to ``[output] variables`` if given)."""
    solution = reference_solution(scenario, scenario_file)
    grid = output_times(scenario) if times is None else np.asarray(times, dtype=float)
    grid = grid[grid <= solution.t_end + 1e-12]  # a standstill stop ends the solution early
    values = solution.outputs(grid)
    columns = ["time", *(scenario.output.variables or [n for n in values if n != "time"])]
    return pd.DataFrame({c: values[c] for c in columns})
