"""From a scenario to results: the model chain of one run.

:func:`run_scenario` takes a scenario (a file, or a :class:`Scenario` built in code) with
overrides, resolves the FMU of each block, checks the interfaces, parameters and connections,
runs the :class:`~hydrocosim.cosim.execution.Execution` (or the monolithic reference), computes
the summary, and writes ``results.csv``, ``results.json``, ``results.parquet``,
``summary.json`` and the plots into the output folder when asked to.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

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

from .. import results as results_io
from ..cosim.adaptive import check_state_support
from ..cosim.algorithms import make_algorithm
from ..cosim.connections import VariableRef, check_connections, check_interface
from ..cosim.execution import Execution, ProgressCallback, RunResult
from ..cosim.fmu_simulator import FMUSimulator
from ..cosim.model import ModelInfo
from ..cosim.observers import TimeSeriesObserver
from ..cosim.ordering import transfer_order
from ..cosim.simulator import ParameterValue, Simulator
from ..cosim.watchdog import GRACE_S, Watchdog, abandon_files, busy_simulator
from ..errors import (
    FMUError,
    InterfaceMismatch,
    InvalidConnectionError,
    ModelError,
    RunInterrupted,
    ScenarioError,
)
from ..phases import PLOTS, phase
from ..signals import Pending, deferred_interrupts
from .events import crossings, event_times
from .fmu_sets import resolve_fmu_paths
from .guards import check_run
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
from .result_paths import (  # re-exported: where results go is part of a run
    default_out_dir,
    override_record,
    run_owner,
    scenario_digest,
    scenario_name,
)
from .scenario import Scenario, ScenarioLike, blame, origins_of, resolve_scenario
from .summary import record, summarize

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


@dataclass
class RunOutput:
    """A finished (or stopped) run and where its files went."""

    scenario: Scenario | None
    """The validated scenario (with overrides); ``None`` for an SSP package without the
    hydrocosim scenario annotation (:func:`hydrocosim.interop.run.run_ssp`)."""
    scenario_file: Path | None
    """The scenario file, or ``None`` for a scenario built in code."""
    result: RunResult
    """Results and run status."""
    summary: dict[str, Any]
    """All metrics (``summary.json``)."""
    out_dir: Path | None
    """Output folder, or ``None`` if nothing was written."""
    files: dict[str, Path] = field(default_factory=dict)
    """Written files by kind (csv, json, parquet, summary, plots...)."""
    previous: Path | None = None
    """``<out>.previous``, if this (incomplete) run moved the folder's earlier set there."""

    @property
    def record(self) -> dict[str, Any]:
        """Machine-readable record for ``--json``."""
        return record(self.summary)

    @property
    def frame(self) -> pd.DataFrame:
        """The results: ``time`` [s] and ``<Block>.<variable>`` columns (units in
        ``results.json``)."""
        return self.result.frame

    @property
    def complete(self) -> bool:
        """False if the run stopped before its end (FMU failure, NaN/Inf, interrupt)."""
        return self.result.complete

    @property
    def error(self) -> str | None:
        """One-line reason of an early stop, or ``None``."""
        return self.result.message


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
    models = {b: s.model for b, s in sims.items()}
    variables = check_output_variables(scenario, scenario_file, models)
    c = scenario.coupling
    control = scenario.step_control()
    if control is not None:
        try:  # before anything is instantiated, naming the FMU that cannot
            check_state_support(sims)
        except ModelError as exc:
            raise ScenarioError(_name(scenario_file), "coupling.step", str(exc)) from None
    order = c.order or transfer_order(models, unit_connections(), BLOCKS)
    return Execution(
        sims,
        unit_connections(),
        make_algorithm(c.scheme, order, c.extrapolation, DERIVATIVE_OUTPUTS),
        start=0.0,
        stop=scenario.scenario.end_time,
        step=control if control is not None else c.fixed_step,
        manipulators=[LoadTorqueManipulator(scenario.load.schedule())],
        observer=TimeSeriesObserver(
            variables,
            scenario.output_steps,
            interval=scenario.output.interval if control is not None else None,
        ),
        parameters=params,
        progress=progress,
        stop_conditions=[standstill_stop()] if scenario.stops_at_standstill else [],
        events=event_times(scenario),
        crossings=crossings(scenario),
        output_interval=scenario.output.interval if control is not None else None,
    )


def result_metadata(
    scenario: Scenario, scenario_file: Path | str | None, execution: Execution, result: RunResult
) -> dict[str, Any]:
    """Metadata stored with the results: scenario, versions, units, FMUs and run status.
    ``scenario_file`` is stored as given: pass the name :func:`scenario_name` makes."""
    units: dict[str, str | None] = {"time": "s"}
    fmus = {}
    for name, sim in execution.simulators.items():
        for v in sim.output_names:
            units[f"{name}.{v}"] = sim.model.variables[v].unit
        fmus[name] = {
            "file": Path(getattr(sim, "path", name)).name,
            "guid": sim.model.guid,
            "generation_tool": sim.model.generation_tool,
            "version": sim.model.version,
        }
    return {
        "scenario": scenario.model_dump(mode="json"),
        "scenario_file": None if scenario_file is None else str(scenario_file),
        "versions": results_io.package_versions(),
        "units": units,
        "fmus": fmus,
        "complete": result.complete,
        "error": result.message,
        "steps_done": result.steps_done,
        "n_steps": result.n_steps,
        "steps_rejected": result.steps_rejected,
        **({"stepping": result.stepping} if result.stepping is not None else {}),
        "fmu_messages": result.messages,
    }


def run_monolithic(
    scenario: Scenario, scenario_file: Path | None, name: str | None = None
) -> tuple[RunResult, dict[str, Any]]:
    """The scenario solved by the monolithic reference (:mod:`hydrocosim.unit.monolithic`), as a
    :class:`RunResult` with the co-simulation's columns, and its metadata (naming the scenario
    ``name``, by default the file's name)."""
    from .monolithic import REFERENCE_OPTIONS, monolithic_columns, monolithic_frame, output_interval

    try:
        frame = monolithic_frame(scenario, _name(scenario_file))
        error = None
    except ArithmeticError as exc:  # solver failure or a shaft-model singularity
        frame = pd.DataFrame(columns=["time", *monolithic_columns(scenario)])
        error = FMUError("monolithic", float("nan"), str(exc))
    interval = output_interval(scenario)
    n = round(scenario.scenario.end_time / interval)
    t_last = float(frame["time"].iloc[-1]) if len(frame) else 0.0
    early = error is None and t_last < scenario.scenario.end_time - 1e-9
    result = RunResult(
        frame,
        complete=error is None,
        error=error,
        n_steps=n,
        steps_done=round(t_last / interval),
        end_reason=f"unit at standstill (omega <= 0) after t = {t_last:.6g} s" if early else None,
    )
    if name is None and scenario_file is not None:
        name = Path(scenario_file).name
    meta = {
        "scenario": scenario.model_dump(mode="json"),
        "scenario_file": name,
        "versions": results_io.package_versions(),
        "solver": {"kind": "monolithic", **REFERENCE_OPTIONS},
        "complete": result.complete,
        "error": result.message,
    }
    return result, meta


def run_scenario(
    scenario: ScenarioLike,
    overrides: Mapping[str, Any] | None = None,
    out_dir: Path | None = None,
    *,
    fmu_paths: Mapping[str, Path] | None = None,
    progress: ProgressCallback | None = None,
    plots: bool = True,
    write: bool = True,
    factory: SimulatorFactory = FMUSimulator,
    monolithic: bool = False,
    force: bool = False,
    scenario_root: Path | None = None,
) -> RunOutput:
    """Run one scenario (a file or a :class:`Scenario`) and write its results (unless
    ``write`` is False) into ``out_dir`` (default :func:`default_out_dir`).

    ``overrides`` are dotted scenario fields (``{"coupling.step": 0.005, "parameters.T_w":
    2.0}``). With ``monolithic`` the scenario is solved by the monolithic reference instead of
    the co-simulation (same results format; default folder ``<scenario>-monolithic``).
    ``fmu_paths`` hands over an FMU per block (see :func:`resolve_fmu_paths`).

    The output folder is checked and locked before anything runs and written as a whole
    (:class:`~hydrocosim.results.ResultFolder`): a folder holding another scenario's results
    is refused unless ``force``; so is a run whose estimated cost or communication step is
    beyond the guards of :mod:`hydrocosim.unit.guards`. ``scenario_root`` is the folder the
    result files name a scenario file outside any ``scenarios`` folder relative to
    (:func:`scenario_name`).

    Raises :class:`ScenarioError`/:class:`ModelError`/:class:`InvalidConnectionError` for bad
    input (an :class:`~hydrocosim.results.OutputError` for the output folder); an FMU failure,
    Ctrl-C, SIGTERM or SIGHUP gives a :class:`RunOutput` with ``complete = False``.
    """
    digest = scenario_digest(scenario)
    scenario, scenario_file = resolve_scenario(scenario, overrides)
    name = scenario_name(scenario_file, scenario_root)
    if not monolithic:  # its cost and its step, before anything is written or started
        try:
            check_run(scenario, _name(scenario_file), force)
        except ScenarioError as exc:
            raise blame(exc, origins_of(overrides)) from None
    writer: results_io.ResultFolder | None = None
    if write:
        folder = (
            Path(out_dir)
            if out_dir is not None
            else default_out_dir(
                scenario, scenario_file, scenario_root=scenario_root, monolithic=monolithic
            )
        )
        writer = results_io.ResultFolder(
            folder,
            owner=run_owner(scenario, name, digest),
            force=force,
            option="out",
            inputs=[scenario_file] if scenario_file is not None else [],
        )
        writer.open()  # checked and locked before the first FMU starts
    pending = Pending()
    try:
        if monolithic:
            result, meta = run_monolithic(scenario, scenario_file, name)
        else:
            try:
                execution = _execution(scenario, scenario_file, fmu_paths, progress, factory)
            except ScenarioError as exc:  # an override is blamed on where it came from
                raise blame(exc, origins_of(overrides)) from None
            rescue = _rescue(execution, scenario, scenario_file, name, writer)
            with Watchdog(rescue) as watchdog:  # the run ends even inside a long FMU call
                execution.on_settle = watchdog.settle
                result = execution.run()
        summary = summarizer(scenario)(
            result.frame,
            scenario,
            result.complete,
            result.message,
            name,
            result.end_reason,
        )
        out = RunOutput(scenario, scenario_file, result, summary, None)
        if writer is not None:
            if not monolithic:
                meta = result_metadata(scenario, name, execution, result)
            meta["overrides"] = override_record(overrides)
            meta["result_set"] = writer.owner
            # a run ended by a signal is to end soon: its results without the plots
            plots = plots and not isinstance(result.error, RunInterrupted)
            pending = commit_run_files(writer, out, meta, plots)
    finally:
        if writer is not None:
            writer.close()
    pending.reraise()
    return out


def _rescue(
    execution: Execution,
    scenario: Scenario,
    scenario_file: Path | None,
    name: str | None,
    writer: results_io.ResultFolder | None,
) -> Callable[[int], str]:
    """What the watchdog does when a signal found the run inside an FMU call that did not
    return in time: the results recorded so far written (incomplete, no plots) and put in
    place, the lock released, the FMUs' extracted files removed; the line it prints."""

    def rescue(signum: int) -> str:
        observer = execution.observer
        frame = observer.to_frame()
        t = observer.last_time
        busy = busy_simulator(execution.simulators, execution.algorithm.order, t)
        error = RunInterrupted(t if t is not None else execution.start, signum)
        error.args = (f"{error}: FMU {busy} did not return from its call within {GRACE_S:g} s",)
        result = RunResult(frame, False, error, execution.n_steps, max(len(frame) - 1, 0))
        summary = summarizer(scenario)(frame, scenario, False, result.message, name, None)
        where = ""
        if writer is not None:
            out = RunOutput(scenario, scenario_file, result, summary, None)
            meta = result_metadata(scenario, name, execution, result)
            commit_run_files(writer, out, meta, plots=False)
            writer.close()
            last = f"{t:.6g}" if t is not None else "0"
            where = f"; the results up to t = {last} s are in {writer.folder} (incomplete)"
        for sim in execution.simulators.values():
            abandon_files(sim)
        return f"hydrocosim: error: {error}{where}"

    return rescue


def _execution(
    scenario: Scenario,
    scenario_file: Path | None,
    fmu_paths: Mapping[str, Path] | None,
    progress: ProgressCallback | None,
    factory: SimulatorFactory,
) -> Execution:
    """The execution of a unit's scenario, or of a plant's (:mod:`.plant`)."""
    from .plant_scenario import PlantScenario

    if isinstance(scenario, PlantScenario):
        from .plant import build_plant_execution

        return build_plant_execution(scenario, scenario_file, fmu_paths, progress, factory)
    paths = resolve_fmu_paths(scenario, scenario_file, fmu_paths)
    return build_execution(scenario, scenario_file, paths, progress, factory)


def summarizer(scenario: Scenario) -> Callable[..., dict[str, Any]]:
    """:func:`~.summary.summarize`, or for a plant
    :func:`~.plant_summary.summarize_plant`."""
    from .plant_scenario import PlantScenario

    if isinstance(scenario, PlantScenario):
        from .plant_summary import summarize_plant

        return summarize_plant
    return summarize


def commit_run_files(
    writer: results_io.ResultFolder, out: RunOutput, meta: dict[str, Any], plots: bool
) -> Pending:
    """Write the files of the run ``out`` into ``writer``'s staging folder and swap them in as
    a whole (:func:`write_run_files`, :meth:`~hydrocosim.results.ResultFolder.commit`); record
    their final paths, the folder and any ``.previous`` on ``out``. A signal that arrives
    meanwhile waits until the set is in place (nothing computed is lost): the returned
    :class:`~hydrocosim.signals.Pending` re-raises it."""
    with deferred_interrupts() as pending:
        staged = write_run_files(
            writer.staging, out.result.frame, meta, out.summary, out.scenario, plots
        )
        writer.commit(out.result.complete)
    out.files.update({k: writer.final(p) for k, p in staged.items()})
    out.out_dir = writer.folder
    out.previous = writer.previous
    return pending


def write_run_files(
    folder: Path,
    frame: pd.DataFrame,
    meta: dict[str, Any],
    summary: dict[str, Any],
    scenario: Scenario | None,
    plots: bool,
) -> dict[str, Path]:
    """Write the files of a run into ``folder``: results (CSV, JSON, Parquet), summary, with
    ``plots`` and a scenario the plots, and with a scenario ``report.html`` (made from those
    files); returns them by kind."""
    files = dict(results_io.write_results(folder, frame, meta))
    files["summary"] = results_io.write_json(folder / "summary.json", summary)
    if scenario is None:  # a package of other FMUs has no metrics to report
        return files
    drawn = plots and bool(len(frame))
    with phase(PLOTS, "writing the plots and report.html" if drawn else "writing report.html"):
        if drawn:
            from .plant_scenario import PlantScenario

            if isinstance(scenario, PlantScenario):
                from .plant_summary import save_plant_plots

                files.update(save_plant_plots(frame, scenario, folder))
            else:
                from .plotting import save_run_plots

                files.update(save_run_plots(frame, scenario, folder))
        from .report import write_report

        files["report"] = write_report(folder)
    return files
