"""Monolithic reference: the scenario's coupled model as one ODE, solved by scipy ``solve_ivp``
(DOP853, tight tolerances, dense output), from the same physics functions the FMUs use.

The result has the co-simulation's format: ``time`` and ``<Block>.<variable>`` columns.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hydrocosim.fmus.physics.coupled import (
    CoupledSystem,
    MonolithicSolution,
    MonolithicSystem,
    integrate_monolithic,
)
from hydrocosim.fmus.physics.parameters import ParameterError, catalogue, parameter_values
from hydrocosim.fmus.physics.plant import WATERWAY_OUTPUTS, PlantSystem
from hydrocosim.fmus.physics.waterway import WaterwayParameters

from ..errors import ScenarioError
from ..phases import REFERENCE, phase
from .plant_scenario import PlantScenario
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


def plant_system(scenario: PlantScenario, scenario_file: Path | str = "") -> PlantSystem:
    """A plant's units (each as :func:`coupled_system`) and its Waterway as one
    :class:`~hydrocosim.fmus.physics.plant.PlantSystem`: the reference has the rigid tunnel
    with a surge tank only (:class:`ScenarioError` on ``waterway.tunnel`` otherwise)."""
    file = str(scenario_file)
    units = []
    for k, unit in enumerate(scenario.unit_scenarios(), start=1):
        try:
            units.append(coupled_system(unit, scenario_file))
        except ScenarioError as exc:
            raise ScenarioError(file, f"units[{k}].{exc.field}", exc.expected) from None
    w = scenario.waterway
    if w is None:
        return PlantSystem(units, scenario.unit_names)
    if w.tunnel != "rigid":
        raise ScenarioError(
            file,
            "waterway.tunnel",
            f"the monolithic reference has the rigid tunnel only, got {w.tunnel!r}; run the "
            f"elastic tunnel as a co-simulation",
        )
    try:
        values = scenario.waterway_values()
        params = WaterwayParameters.from_mapping(values, scenario.outlets, w.surge_tank, False)
    except ValueError as exc:
        raise ScenarioError(file, "waterway", str(exc)) from None
    return PlantSystem(units, scenario.unit_names, params)


def reference_solution(
    scenario: Scenario, scenario_file: Path | str = "", **options: float | str
) -> MonolithicSolution:
    """Dense monolithic solution of the scenario (a unit's or a plant's) over [0, end_time].

    With the characteristic turbine the water column is stiff where the vanes close (its
    stiffness grows as 1/Y), so the reference takes LSODA (which switches to BDF there) in
    place of DOP853 unless ``method`` is given.
    """
    system: MonolithicSystem = (
        plant_system(scenario, scenario_file)
        if isinstance(scenario, PlantScenario)
        else coupled_system(scenario, scenario_file)
    )
    settings: dict[str, Any] = {**REFERENCE_OPTIONS, **options}
    if getattr(system, "characteristic", None) is not None and "method" not in options:
        settings["method"] = CHARACTERISTIC_METHOD
    detail = (
        f"solving the monolithic reference of case {scenario.scenario.case} "
        f"({settings.get('method')}, rtol {settings.get('rtol'):g}) to "
        f"t = {scenario.scenario.end_time:g} s"
    )
    with phase(REFERENCE, detail) as p:
        return integrate_monolithic(
            system,
            scenario.scenario.end_time,
            stop_at_standstill=scenario.stops_at_standstill,
            progress=p.advance,
            **settings,
        )


ADAPTIVE_OUTPUT_INTERVAL = 0.01
"""Output interval [s] of a monolithic run of a scenario with adaptive steps and no
``output.interval`` (the co-simulation's own points are the accepted steps)."""


def output_interval(scenario: Scenario) -> float:
    """The interval [s] of the scenario's output grid: the step times the output steps, or,
    with adaptive steps, ``output.interval`` (default :data:`ADAPTIVE_OUTPUT_INTERVAL`)."""
    c = scenario.coupling
    if c.is_adaptive:
        return scenario.output.interval or ADAPTIVE_OUTPUT_INTERVAL
    return c.fixed_step * scenario.output_steps


def output_times(scenario: Scenario) -> np.ndarray:
    """The co-simulation's output grid: t_k = k * interval (never accumulated), the end time
    last (adaptive steps: an interval need not divide it)."""
    interval = output_interval(scenario)
    end = scenario.scenario.end_time
    n = round(end / interval)
    if scenario.coupling.is_adaptive:
        grid = np.arange(math.floor(end / interval + 1e-9) + 1) * interval
        return grid if math.isclose(grid[-1], end) else np.append(grid, end)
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


def monolithic_columns(scenario: Scenario) -> list[str]:
    """The result columns of the scenario's monolithic reference (without ``time``)."""
    if not isinstance(scenario, PlantScenario):
        return list(CoupledSystem.output_names)
    columns = [f"{n}.{c}" for n in scenario.unit_names for c in CoupledSystem.output_names]
    return columns + (list(WATERWAY_OUTPUTS) if scenario.waterway is not None else [])
