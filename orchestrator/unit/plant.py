"""A plant of several units on one waterway, as the generic master sees it (docs/plant.md).

Each unit is its three FMUs under the unit's name (``unit1.PenstockTurbine``,
``unit1.GovernorServo``, ``unit1.Shafting``), loaded and checked as a unit alone
(:func:`~hydrocosim.unit.unit_execution.load_unit`); the Waterway is one more FMU. The plant is data
for the master: the units' connections under their prefixes, the Waterway's (each unit's
penstock flow to an outlet, the manifold head to each unit's ``inlet_head``), a load-torque
manipulator per unit whose load changes (a constant load is the input's start value), a
standstill stop per unit, and the transfer order computed from the FMUs' declared output
dependencies. Nothing here is specific to a number of units.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from hydrocosim.fmus.interface import FORMULATION
from hydrocosim.fmus.physics.parameters import ParameterError, parameter_values

from ..cosim.connections import Connection, VariableRef, check_interface
from ..cosim.execution import Execution, ProgressCallback
from ..cosim.model import ModelInfo
from ..cosim.simulators import ParameterValue, Simulator
from ..errors import InterfaceMismatch, InvalidConnectionError, ModelError, ScenarioError
from .fmu_sets import built_fmus, resolve_fmu_paths
from .interface import (
    BLOCKS,
    DERIVATIVE_OUTPUTS,
    LOAD_TORQUE_INPUT,
    PENSTOCK_TURBINE,
    SHAFTING,
    standstill_stop,
    unit_connections,
)
from .loads import LoadTorqueManipulator
from .plant_scenario import WATERWAY, PlantScenario
from .scenario import FMU_KINDS, Scenario
from .unit_execution import SimulatorFactory, coupled_execution, load_unit

INLET_HEAD = "inlet_head"
"""The PenstockTurbine input that takes the manifold head."""
INLET_FLOW = "inlet_flow"
"""The penstock's flow at the manifold where it differs from the turbine's (elastic)."""
RATED = ("H_r", "Q_r")
"""The rated point the units and the Waterway share."""


def waterway_interface(outlets: int) -> dict[str, tuple[str, str]]:
    """The documented interface of the Waterway with ``outlets`` outlets."""
    out = {f"flow_{k}": ("input", "pu") for k in range(1, outlets + 1)}
    out.update(
        manifold_head=("output", "pu"),
        tank_level=("output", "m"),
        tunnel_flow=("output", "m3/s"),
        tank_flow=("output", "m3/s"),
        outflow=("output", "m3/s"),
    )
    return out


def prefixed(prefix: str, connections: list[Connection]) -> list[Connection]:
    """``connections`` between the blocks of unit ``prefix`` (``Shafting.speed`` ->
    ``unit1.Shafting.speed``)."""

    def ref(r: VariableRef) -> VariableRef:
        return VariableRef(f"{prefix}.{r.block}", r.variable)

    return [Connection(ref(c.source), ref(c.target)) for c in connections]


def waterway_connections(names: list[str], penstocks: Mapping[str, ModelInfo]) -> list[Connection]:
    """Unit k's penstock flow -> ``Waterway.flow_k`` (its ``inlet_flow`` where the FMU has
    one: the elastic penstock's inlet node) and ``Waterway.manifold_head`` -> every unit's
    ``inlet_head``."""
    out = []
    for k, name in enumerate(names, start=1):
        block = f"{name}.{PENSTOCK_TURBINE}"
        flow = INLET_FLOW if INLET_FLOW in penstocks[block].names("output") else "flow"
        out.append(Connection(VariableRef(block, flow), VariableRef(WATERWAY, f"flow_{k}")))
        out.append(
            Connection(VariableRef(WATERWAY, "manifold_head"), VariableRef(block, INLET_HEAD))
        )
    return out


def waterway_fmu_path(
    scenario: PlantScenario, scenario_file: Path | None, fmu_paths: Mapping[str, Path] | None
) -> Path:
    """The Waterway's FMU: ``[waterway] fmu`` (a kind or a file relative to the scenario
    file), else a handed-over one (``fmu_paths["Waterway"]``), else the built one of the
    plant's ``[fmus] kind``."""
    assert scenario.waterway is not None
    file = str(scenario_file) if scenario_file is not None else "<scenario>"
    entry = scenario.waterway.fmu
    if entry is not None and entry not in FMU_KINDS:
        base = scenario_file.parent if scenario_file is not None else Path.cwd()
        path = Path(entry) if Path(entry).is_absolute() else (base / entry).resolve()
        if not path.is_file():
            raise ScenarioError(
                file, "waterway.fmu", f"expected a kind (pythonfmu, native) or an FMU file, {path}"
            )
        return path
    if entry is None and fmu_paths is not None and WATERWAY in fmu_paths:
        return Path(fmu_paths[WATERWAY])
    kind = entry or scenario.fmus.kind
    built = built_fmus(kind, scenario.fmus.fmi)
    if WATERWAY not in built:
        raise ModelError(f"{file}: waterway: the {kind} FMUs have no {WATERWAY} model")
    return built[WATERWAY]


def waterway_parameters(
    scenario: PlantScenario, model: ModelInfo, scenario_file: Path | None
) -> dict[str, ParameterValue]:
    """The Waterway's parameters: its catalogue values
    (:meth:`~hydrocosim.unit.plant_scenario.PlantScenario.waterway_values`), the formulation,
    the substep, and ``[waterway]``'s own."""
    assert scenario.waterway is not None
    file = str(scenario_file) if scenario_file is not None else "<scenario>"
    try:
        values = scenario.waterway_values()
    except ParameterError as exc:
        raise ScenarioError(file, "parameters", str(exc)) from None
    names = set(model.names("parameter"))
    absent = [n for n in values if n not in names]
    if absent:
        raise ModelError(f"FMU of block {WATERWAY} lacks catalogue parameters {', '.join(absent)}")
    params: dict[str, ParameterValue] = dict(values)
    params["formulation"] = FORMULATION.value(scenario.scenario.formulation)
    if "substep" in scenario.parameters:
        params["substep"] = scenario.parameters["substep"]
    params["surge_tank"] = scenario.waterway.surge_tank
    params["elastic_tunnel"] = scenario.waterway.tunnel == "elastic"
    params["outlets"] = scenario.outlets
    return params


def check_rated_point(scenario: PlantScenario, units: list[Scenario], file: str) -> None:
    """Every unit on the waterway has the Waterway's rated head and flow (``ScenarioError``
    naming the unit's parameter otherwise)."""
    plant = scenario.model_values()
    for k, unit in enumerate(units, start=1):
        values = unit.model_values()
        for name in RATED:
            if values[name] != plant[name]:
                raise ScenarioError(
                    file,
                    f"units[{k}].parameters.{name}",
                    f"expected the plant's {name} = {plant[name]:g}: the units on one waterway "
                    f"share its rated head H_r and flow Q_r, got {values[name]:g}",
                )


def _unit_error(
    exc: ScenarioError, k: int, fields: set[str], parameters: Mapping[str, object]
) -> ScenarioError:
    """``exc`` of unit ``k``'s scenario, its field named in the unit's table where the unit set
    it (``units[2].parameters.Q_r``, ``units[2].fmus.PenstockTurbine``)."""
    section, _, rest = exc.field.partition(".")
    own = rest in parameters if section == "parameters" else section in fields
    if not own:
        return exc
    return type(exc)(exc.file, f"units[{k}].{exc.field}", exc.expected)


def build_plant_execution(
    scenario: PlantScenario,
    scenario_file: Path | None,
    fmu_paths: Mapping[str, Path] | None = None,
    progress: ProgressCallback | None = None,
    factory: SimulatorFactory | None = None,
) -> Execution:
    """The execution of a plant (simulators loaded, nothing instantiated yet): every unit's
    blocks checked as :func:`~.unit_execution.load_unit` checks a unit's, the Waterway's
    interface, parameters and the plant's connections, before any FMU starts."""
    from ..cosim.simulators import FMUSimulator

    make = factory or FMUSimulator
    file = str(scenario_file) if scenario_file is not None else "<scenario>"
    units = scenario.unit_scenarios()
    names = scenario.unit_names
    waterway_names = set(parameter_values(block=WATERWAY)) if scenario.waterway else set()
    sims: dict[str, Simulator] = {}
    params: dict[str, dict[str, ParameterValue]] = {}
    connections: list[Connection] = []
    manipulators = []
    derivatives: dict[VariableRef, str] = {}
    stops = []
    if scenario.waterway is not None:
        check_rated_point(scenario, units, file)
    for k, (name, unit) in enumerate(zip(names, units, strict=True)):
        own = scenario.units[k].parameters
        optional = frozenset(n for n in scenario.parameters if n in waterway_names and n not in own)
        try:
            paths = resolve_fmu_paths(unit, scenario_file, fmu_paths)
            unit_sims, unit_params = load_unit(unit, scenario_file, paths, make, name, optional)
        except ScenarioError as exc:  # a unit's own field: named as the unit's
            raise _unit_error(exc, k + 1, scenario.units[k].model_fields_set, own) from None
        sims.update(unit_sims)
        params.update(unit_params)
        connections += prefixed(name, unit_connections())
        shafting = f"{name}.{LOAD_TORQUE_INPUT[0]}"
        if unit.load.changes:
            load_input = VariableRef(shafting, LOAD_TORQUE_INPUT[1])
            manipulators.append(LoadTorqueManipulator(unit.load.schedule(), load_input))
        else:  # a constant load is the input's start value: nothing to drive at each step
            params[shafting][LOAD_TORQUE_INPUT[1]] = float(unit.load.initial)
        derivatives.update(
            {VariableRef(f"{name}.{r.block}", r.variable): d for r, d in DERIVATIVE_OUTPUTS.items()}
        )
        if scenario.scenario.stop_at_standstill:
            stops.append(standstill_stop(f"{name}.{SHAFTING}"))
    if scenario.waterway is not None:
        penstocks = {
            f"{n}.{PENSTOCK_TURBINE}": sims[f"{n}.{PENSTOCK_TURBINE}"].model for n in names
        }
        for block, model in penstocks.items():
            if INLET_HEAD not in model.names("input"):
                raise ModelError(
                    f"FMU of block {block} has no input {INLET_HEAD!r}: it cannot take the head of "
                    f"a waterway's manifold"
                )
        path = waterway_fmu_path(scenario, scenario_file, fmu_paths)
        sims[WATERWAY] = make(WATERWAY, path)
        model = sims[WATERWAY].model
        try:
            check_interface({WATERWAY: model}, {WATERWAY: waterway_interface(scenario.outlets)})
        except InvalidConnectionError as exc:
            if scenario.waterway.fmu is None:
                raise
            raise InterfaceMismatch(file, "waterway.fmu", f"expected a Waterway: {exc}") from None
        params[WATERWAY] = waterway_parameters(scenario, model, scenario_file)
        connections += waterway_connections(names, penstocks)
    # ties in the order of the units' blocks, as a unit alone lists them, the Waterway last
    listed = [f"{n}.{b}" for n in names for b in BLOCKS] + [WATERWAY]
    return coupled_execution(
        scenario,
        scenario_file,
        file,
        sims,
        params,
        connections,
        listed,
        derivatives,
        manipulators,
        stops,
        progress,
    )
