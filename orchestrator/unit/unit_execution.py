"""The execution of one unit's scenario: each block's FMU loaded and checked (interface,
content, parameters), the scenario's parameters and choices set, the output variables checked,
and the blocks connected under the scenario's coupling algorithm (:func:`build_execution`);
a plant builds its units with the same functions (:mod:`.plant`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from hydrocosim.fmus.integrity import content_problem
from hydrocosim.fmus.interface import FORMULATION, GOVERNOR_MODE, block_problem
from hydrocosim.fmus.physics.governor import ClosureLaw
from hydrocosim.fmus.physics.parameters import (
    BLOCK_VARIANTS,
    ParameterError,
    catalogue,
    parameter_values,
)
from hydrocosim.fmus.physics.turbine import PARAMETER_NAMES as RUNNER_PARAMETERS
from hydrocosim.fmus.tables import closure_law_parameters

from ..cosim.adaptive import check_state_support
from ..cosim.algorithms import make_algorithm
from ..cosim.connections import Connection, VariableRef, check_connections, check_interface
from ..cosim.events import Crossing
from ..cosim.execution import Execution, ProgressCallback
from ..cosim.fmu_simulator import FMUSimulator
from ..cosim.manipulators import Manipulator
from ..cosim.model import ModelInfo
from ..cosim.observers import TimeSeriesObserver
from ..cosim.ordering import transfer_order
from ..cosim.simulator import ParameterValue, Simulator
from ..cosim.stopping import StopCondition
from ..errors import (
    InterfaceMismatch,
    InvalidConnectionError,
    ModelError,
    ScenarioError,
)
from .events import crossings, event_times
from .interface import (
    BLOCKS,
    DERIVATIVE_OUTPUTS,
    GOVERNOR_SERVO,
    LOAD_TORQUE_INPUT,
    PENSTOCK_TURBINE,
    UNIT_INTERFACE,
    standstill_stop,
    unit_connections,
)
from .loads import LoadTorqueManipulator
from .scenario import Scenario

SimulatorFactory = Callable[[str, Path], Simulator]
"""Makes the simulator of a block from its name and FMU path (default :class:`FMUSimulator`)."""

MANAGED_PARAMETERS = {
    "formulation": "[scenario] formulation",
    "mode": "[governor] mode",
    "closure_law_points": "[governor] law",
    "closure_law_time": "[governor] law",
    "closure_law_opening": "[governor] law",
    "closure_law": "[governor] law",
    "characteristic_turbine": "[fmus] turbine",
}
"""FMU parameters the scenario sets from its own fields, not from ``[parameters]``
(``closure_law``: the String form of FMUs of hydrocosim 0.2)."""
CHOICES = {"formulation": FORMULATION, "mode": GOVERNOR_MODE}
"""The Enumerations of the choices the scenario makes."""


def block_parameters(
    scenario: Scenario,
    models: Mapping[str, ModelInfo],
    scenario_file: Path | str | None,
    optional: frozenset[str] = frozenset(),
) -> dict[str, dict[str, ParameterValue]]:
    """Parameters to set in each block: the parameter set with ``[parameters]`` overrides,
    the formulation, and the governor mode and closure law.

    Every catalogue parameter of a block must exist in its FMU (:class:`ModelError`); every
    override must be a parameter of at least one FMU (:class:`ScenarioError`), but for the
    ``optional`` ones, which the FMUs may lack (they are then not set).
    """
    file = _name(scenario_file)
    fmu_params = {b: set(m.names("parameter")) for b, m in models.items()}
    cat = catalogue()
    cat_overrides: dict[str, float] = {}
    extra: dict[str, ParameterValue] = {}
    for name, value in scenario.parameters.items():
        if name in MANAGED_PARAMETERS:
            raise ScenarioError(
                file,
                f"parameters.{name}",
                f"set through {MANAGED_PARAMETERS[name]}, not [parameters]",
            )
        owners = [b for b, names in fmu_params.items() if name in names]
        if not owners and name in optional:
            continue
        if not owners:
            from .hints import did_you_mean

            known = sorted(set().union(*fmu_params.values()) - set(MANAGED_PARAMETERS))
            raise ScenarioError(
                file,
                f"parameters.{name}",
                f"expected a parameter of the FMUs ({', '.join(known)})"
                + did_you_mean(name, known),
            )
        if name in cat:
            if isinstance(value, bool):
                raise ScenarioError(file, f"parameters.{name}", "expected a number")
            cat_overrides[name] = float(value)
        else:
            extra[name] = value
    out: dict[str, dict[str, ParameterValue]] = {}
    for block, model in models.items():
        try:
            values: dict[str, float] = {}
            for owner in catalogue_blocks(block, fmu_params[block], scenario.fmus.waterway):
                values.update(
                    parameter_values(scenario.scenario.parameter_set, cat_overrides, block=owner)
                )
        except ParameterError as exc:
            raise ScenarioError(file, "parameters", str(exc)) from None
        for name in [n for n in values if n not in fmu_params[block]]:
            # an FMU without the runner's coefficients (built before they were parameters) has
            # the paper's runner: it may run it, never another one
            if name in RUNNER_PARAMETERS and values[name] == cat[name].value:
                del values[name]
        absent = [n for n in values if n not in fmu_params[block]]
        if absent:
            raise ModelError(f"FMU of block {block} lacks catalogue parameters {', '.join(absent)}")
        params: dict[str, ParameterValue] = dict(values)
        params.update({n: v for n, v in extra.items() if n in fmu_params[block]})
        if "formulation" in fmu_params[block]:
            params["formulation"] = _choice(model, "formulation", scenario.scenario.formulation)
        if block == PENSTOCK_TURBINE and scenario.fmus.turbine == "characteristic":
            if "characteristic_turbine" in fmu_params[block]:
                params["characteristic_turbine"] = True
            else:
                raise ModelError(
                    "FMU of block PenstockTurbine has no characteristic_turbine parameter "
                    '([fmus] turbine = "characteristic")'
                )
        if block == GOVERNOR_SERVO:
            if "mode" in fmu_params[block]:
                params["mode"] = _choice(model, "mode", scenario.governor.mode)
            if scenario.is_closure_law:
                params.update(_closure_law(model, scenario.governor.closure_law()))
        for name, given in params.items():
            var = model.variables.get(name)
            if var is None:  # an element of an FMI 3.0 array (the law's points: numbers)
                continue
            if var.type == "Boolean" and not isinstance(given, bool):
                raise ScenarioError(file, f"parameters.{name}", "expected true or false")
            if var.is_real and isinstance(given, bool):
                raise ScenarioError(file, f"parameters.{name}", "expected a number")
        out[block] = params
    return out


def _choice(model: ModelInfo, name: str, label: str) -> ParameterValue:
    """The value of choice ``label`` (``per-unit``) for the FMU's parameter ``name``: the
    Enumeration's value (:mod:`hydrocosim.fmus.interface`), or the label itself where the FMU
    takes it as a String (hydrocosim 0.2)."""
    if model.variables[name].type == "String":
        return label
    return CHOICES[name].value(label)


def _closure_law(model: ModelInfo, law: ClosureLaw) -> dict[str, ParameterValue]:
    """The GovernorServo parameters of ``law``: the point count and the points' arrays, or the
    String ``closure_law`` of an FMU of hydrocosim 0.2."""
    if "closure_law_points" in model.variables:
        return closure_law_parameters(law)
    if "closure_law" in model.variables:
        return {"closure_law": law.to_text()}
    raise ModelError("FMU of block GovernorServo has no closure_law_points parameter")


def catalogue_blocks(block: str, fmu_parameters: set[str], waterway: str = "rigid") -> list[str]:
    """The catalogue blocks whose parameters the FMU in ``block``'s place takes: the block's
    own, the model the waterway selects for it (``ElasticPenstockTurbine`` for PenstockTurbine
    with ``waterway = "elastic"``: an FMU there without the elastic geometry is refused as
    lacking it), and each variant of the block
    (:data:`~hydrocosim.fmus.physics.parameters.BLOCK_VARIANTS`) whose parameters the FMU
    declares (an elastic FMU named by file)."""
    from .fmu_sets import block_model

    cat = catalogue()
    out = [block]
    selected = block_model(block, waterway)
    for variant in BLOCK_VARIANTS.get(block, ()):
        declared = any(p.block == variant and p.name in fmu_parameters for p in cat.values())
        if variant == selected or declared:
            out.append(variant)
    return out


def _name(scenario_file: Path | str | None) -> str:
    """How messages name the scenario: its file, or ``<scenario>`` for one built in code."""
    return "<scenario>" if scenario_file is None else str(scenario_file)


def load_unit(
    scenario: Scenario,
    scenario_file: Path | None,
    fmu_paths: Mapping[str, Path],
    factory: SimulatorFactory = FMUSimulator,
    prefix: str = "",
    optional: frozenset[str] = frozenset(),
) -> tuple[dict[str, Simulator], dict[str, dict[str, ParameterValue]]]:
    """The simulators of one unit's blocks (named ``<prefix>.<Block>`` with a prefix, as the
    units of a plant) and their parameters, after checking the FMUs' interfaces, the unit's
    connections and parameters, before anything is instantiated.

    A block that lacks a documented variable, or declares it with another causality or unit,
    is refused (:class:`InvalidConnectionError`). An FMU named in the scenario's ``[fmus]``
    that cannot be used is a :class:`ScenarioError` on that field. ``optional`` are
    ``[parameters]`` names the unit's FMUs may lack (a plant's Waterway parameters).
    """
    file = _name(scenario_file)
    given_files = scenario.fmus.files()

    def given(block: str, exc: Exception, expected: str) -> Exception:
        if block not in given_files:
            return exc
        return ScenarioError(file, f"fmus.{block}", f"expected {expected}: {exc}")

    sims: dict[str, Simulator] = {}
    for b in BLOCKS:
        try:
            sims[b] = factory(f"{prefix}.{b}" if prefix else b, Path(fmu_paths[b]))
        except ModelError as exc:
            raise given(b, exc, "an FMI 2.0 or 3.0 co-simulation FMU") from None
    models = {b: s.model for b, s in sims.items()}
    sources = {b: str(fmu_paths[b]) for b in given_files}
    for b in given_files:  # a swapped FMU: named by the scenario's field
        try:
            check_interface({b: models[b]}, {b: UNIT_INTERFACE[b]}, sources=sources)
        except InvalidConnectionError as exc:
            raise InterfaceMismatch(
                file, f"fmus.{b}", f"expected an FMU with the interface of {b}: {exc}"
            ) from None
    check_interface(models, UNIT_INTERFACE, sources=sources)
    check_connections(models, unit_connections(), [VariableRef(*LOAD_TORQUE_INPUT)])
    for b in BLOCKS:  # the interface is right, but is it the FMU that was built?
        problem = content_problem(fmu_paths[b])  # one of ours, edited after its build
        if problem is not None:
            raise given(b, ModelError(f"FMU {fmu_paths[b]}: {problem}"), "an unedited FMU")
    try:
        params = block_parameters(scenario, models, scenario_file, optional)
    except ModelError as exc:
        culprit = next((b for b in given_files if f"block {b} " in str(exc)), None)
        raise (
            given(culprit, exc, f"an FMU with the parameters of {culprit}") if culprit else exc
        ) from None
    for b, info in models.items():  # what the model (an FMU named by file too) refuses
        problem = block_problem(info.model_name, params[b])
        if problem is not None:
            raise ScenarioError(file, "parameters", f"the {info.model_name} block: {problem}")
    if prefix:
        return {s.name: s for s in sims.values()}, {f"{prefix}.{b}": v for b, v in params.items()}
    return sims, params


def check_output_variables(
    scenario: Scenario, scenario_file: Path | None, models: Mapping[str, ModelInfo]
) -> list[VariableRef] | None:
    """The ``[output] variables`` as references to real outputs of the blocks (``None``:
    every output), or a :class:`ScenarioError` on that field before anything is
    instantiated. A name is read with the longest block name it starts with
    (``unit1.Shafting.speed``: block ``unit1.Shafting``)."""
    if not scenario.output.variables:
        return None
    refs = []
    for text in scenario.output.variables:
        ref = VariableRef.parse_among(text, models)
        model = models.get(ref.block)
        outputs = [n for n in model.names("output") if model.variables[n].is_real] if model else []
        if ref.variable not in outputs:
            where = (
                f"the real outputs of {ref.block} are {', '.join(outputs)}"
                if model
                else f"the blocks are {', '.join(models)}"
            )
            raise ScenarioError(
                _name(scenario_file),
                "output.variables",
                f"expected outputs of the blocks, got {str(ref)!r} ({where})",
            )
        refs.append(ref)
    return refs


def build_execution(
    scenario: Scenario,
    scenario_file: Path | None,
    fmu_paths: Mapping[str, Path],
    progress: ProgressCallback | None = None,
    factory: SimulatorFactory = FMUSimulator,
) -> Execution:
    """The execution of one scenario (simulators loaded, nothing instantiated yet), after the
    checks of :func:`load_unit` and :func:`check_output_variables`. The blocks transfer in
    ``[coupling] order``, by default in the order of their FMUs' declared direct feedthrough
    (:func:`~hydrocosim.cosim.ordering.transfer_order`; an algebraic loop is refused)."""
    sims, params = load_unit(scenario, scenario_file, fmu_paths, factory)
    return coupled_execution(
        scenario,
        scenario_file,
        _name(scenario_file),
        sims,
        params,
        unit_connections(),
        BLOCKS,
        DERIVATIVE_OUTPUTS,
        [LoadTorqueManipulator(scenario.load.schedule())],
        [standstill_stop()] if scenario.stops_at_standstill else [],
        progress,
        order=scenario.coupling.order,
        events=event_times(scenario),
        crossings=crossings(scenario),
    )


def coupled_execution(
    scenario: Scenario,
    scenario_file: Path | None,
    name: str,
    sims: Mapping[str, Simulator],
    params: Mapping[str, Mapping[str, ParameterValue]],
    connections: Sequence[Connection],
    listed: Sequence[str],
    derivatives: Mapping[VariableRef, str],
    manipulators: Sequence[Manipulator],
    stop_conditions: Sequence[StopCondition],
    progress: ProgressCallback | None,
    order: Sequence[str] | None = None,
    events: Sequence[float] = (),
    crossings: Sequence[Crossing] = (),
) -> Execution:
    """The execution of loaded simulators (nothing instantiated yet) under the scenario's
    coupling, step and output (a unit's or a plant's, :mod:`.plant`), after the checks of
    :func:`check_output_variables` and, for adaptive steps, of the FMUs' state support (an
    error names ``name``). The blocks transfer in ``order``, by default in the order of their
    FMUs' declared direct feedthrough, ties in the order ``listed``
    (:func:`~hydrocosim.cosim.ordering.transfer_order`; an algebraic loop is refused)."""
    models = {b: s.model for b, s in sims.items()}
    variables = check_output_variables(scenario, scenario_file, models)
    c = scenario.coupling
    control = scenario.step_control()
    if control is not None:
        try:  # before anything is instantiated, naming the FMU that cannot
            check_state_support(sims)
        except ModelError as exc:
            raise ScenarioError(name, "coupling.step", str(exc)) from None
    order = order or transfer_order(models, connections, listed)
    return Execution(
        sims,
        connections,
        make_algorithm(c.scheme, order, c.extrapolation, derivatives),
        start=0.0,
        stop=scenario.scenario.end_time,
        step=control if control is not None else c.fixed_step,
        manipulators=manipulators,
        observer=TimeSeriesObserver(
            variables,
            scenario.output_steps,
            interval=scenario.output.interval if control is not None else None,
        ),
        parameters=params,
        progress=progress,
        stop_conditions=stop_conditions,
        events=events,
        crossings=crossings,
        output_interval=scenario.output.interval if control is not None else None,
    )
