"""``hydrocosim run system.ssp``: the master runs an SSP package directly.

The package's FMUs are unpacked into a temporary folder, its parameter sets are applied
before initialisation and its connections wired; the components step on the package's step.

* Any package: the generic master (:mod:`hydrocosim.cosim`) alone, Jacobi with held inputs and
  the components in the order of their FMUs' declared direct feedthrough (ModelStructure; file
  order among equals; an algebraic loop between them is refused, naming it) unless an
  ``algorithm`` is given; the results files are written, without metrics.
* A package that carries the hydrocosim scenario annotation (``hydrocosim export``): the unit's
  layer as well, the scenario's scheme and dependency order, the unit's derivative pairs for the
  input extrapolation, the restart of the extrapolation at load steps, the standstill stop, the
  metrics and plots. It gives the same results as ``hydrocosim run`` of its scenario, to the
  last bit (for load changes on the communication grid, as the paper's are): the LoadSchedule
  component outputs exactly the values the load manipulator would write.
"""

from __future__ import annotations

import contextlib
import copy
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from hydrocosim.fmus.integrity import content_problem
from hydrocosim.fmus.physics.load_schedule import LoadTable
from hydrocosim.fmus.tables import load_table_of

from .. import results as results_io
from ..cosim.algorithms import ALGORITHMS, EXTRAPOLATIONS, CouplingAlgorithm, make_algorithm
from ..cosim.connections import VariableRef
from ..cosim.execution import Execution, ProgressCallback
from ..cosim.fmu_simulator import FMUSimulator
from ..cosim.isolation import run_isolated
from ..cosim.manipulators import Manipulator, Schedule, ScheduleManipulator
from ..cosim.observers import TimeSeriesObserver
from ..cosim.ordering import transfer_order
from ..cosim.simulator import Simulator
from ..cosim.stopping import StopCondition
from ..errors import ModelError, ScenarioError
from ..signals import Pending
from ..unit.interface import BLOCKS, DERIVATIVE_OUTPUTS, SHAFTING, standstill_stop
from ..unit.plant_scenario import PlantScenario
from ..unit.result_paths import override_record, scenario_name
from ..unit.runner import RunOutput, commit_run_files, summarizer
from ..unit.scenario import Scenario, origins_of, validate_scenario
from .ssp import (
    ANNOTATION_TYPE,
    COUPLING_ANNOTATION_TYPE,
    SSD_FILE,
    SspSystem,
    check_experiment,
    extract_fmus,
    read_ssp,
    ssp_temp_dir,
)


def _annotation_scenario(system: SspSystem, path: Path | None) -> Scenario | None:
    """The package's hydrocosim scenario, validated (with the experiment's stop time and step,
    which rule); :class:`ScenarioError` naming the annotation's field if it is malformed."""
    if system.scenario is None:
        return None
    data = copy.deepcopy(system.scenario)
    info, coupling = data.get("scenario"), data.get("coupling")
    if isinstance(info, dict) and system.stop is not None:
        info["end_time"] = system.stop
    if isinstance(coupling, dict) and system.step is not None:
        coupling["step"] = system.step
    name = f"{path or system.name}: {SSD_FILE}: Annotation {ANNOTATION_TYPE}"
    return validate_scenario(data, name)


class LoadJumps(Manipulator):
    """Drives nothing; tells the coupling where the load steps (the LoadSchedule component's
    output jumps), so that input extrapolation restarts there as it does after the load
    manipulator's steps in ``hydrocosim run``."""

    def __init__(self, schedule: Schedule) -> None:
        self.schedule = schedule
        """The scenario's load schedule."""

    @property
    def targets(self) -> list[VariableRef]:
        return []

    def bind(self, simulators: Mapping[str, Simulator]) -> None:
        pass

    def apply(self, time: float) -> None:
        pass

    def jumps_in(self, start: float, stop: float) -> bool:
        return self.schedule.jumps_in(start, stop)


def ssp_execution(
    system: SspSystem,
    fmu_files: Mapping[str, Path],
    algorithm: CouplingAlgorithm | None = None,
    progress: ProgressCallback | None = None,
    stop: float | None = None,
    path: Path | None = None,
) -> Execution:
    """The execution of an SSP system with its FMUs unpacked at ``fmu_files``.

    Without a hydrocosim scenario annotation nothing of the hydropower unit is used: the
    ``algorithm`` (default Jacobi, held inputs, the order of the FMUs' declared direct
    feedthrough, :func:`~hydrocosim.cosim.ordering.transfer_order`) steps the components as
    they are.
    With it and without an ``algorithm`` the package runs as it says: the scheme, order and
    extrapolation it was made for (annotation ``org.hydrocosim.coupling``; else the
    scenario's), the unit's derivative pairs, the standstill stop, and its master inputs (the
    LoadSchedule component's schedule applied as the scenario run's load manipulator, so that
    a package exported by hydrocosim gives the scenario's results to the last bit, ramps and
    off-grid changes included). An explicit ``algorithm`` (a tool's scheme) runs the
    components exactly as connected. Parameters are checked against the FMUs first
    (:func:`check_parameters`, exit 2 naming the ``.ssv``).
    """
    end = stop if stop is not None else system.stop
    where = path or Path(system.name)
    if end is None or system.step is None:
        raise ScenarioError(
            str(where),
            f"{SSD_FILE}: DefaultExperiment",
            "expected a stopTime and an OSP FixedStepAlgorithm baseStepSize",
        )
    check_experiment(system, where, end)
    sims = {}
    for name, comp in system.components.items():
        field = f"{SSD_FILE}: Component {name} source {comp.source}"
        problem = content_problem(fmu_files[name])  # one of ours, edited after its build
        if problem is not None:
            raise ScenarioError(str(where), field, problem)
        try:
            sims[name] = FMUSimulator(name, Path(fmu_files[name]))
        except ModelError as exc:  # named by the package's member, not the unpacked copy
            message = str(exc).replace(str(fmu_files[name]), comp.source)
            raise ScenarioError(str(where), field, message) from None
    check_parameters(system, sims, where)
    scenario = _annotation_scenario(system, path)
    connections = list(system.connections)
    manipulators: list[Manipulator] = []
    stops: list[StopCondition] = []
    models = {n: s.model for n, s in sims.items()}
    if scenario is None:  # any package: the generic master only
        if algorithm is None:
            algorithm = make_algorithm(
                "jacobi", transfer_order(models, connections, system.order())
            )
    else:  # exported by hydrocosim: the unit's order, derivative pairs, load and stop
        if algorithm is None:
            c = scenario.coupling
            blocks = {n: m for n, m in models.items() if n in BLOCKS}
            coupling = system.coupling or {
                "scheme": c.scheme,
                "order": list(c.order or transfer_order(blocks, connections, BLOCKS)),
                "extrapolation": c.extrapolation,
            }
            field = f"{SSD_FILE}: Annotation {COUPLING_ANNOTATION_TYPE} Coupling"
            if (
                coupling["scheme"] not in ALGORITHMS
                or coupling["extrapolation"] not in EXTRAPOLATIONS
            ):
                raise ScenarioError(
                    str(where),
                    field,
                    f"expected a scheme of {', '.join(ALGORITHMS)} and an extrapolation of "
                    f"{', '.join(EXTRAPOLATIONS)}, got {coupling['scheme']!r}, "
                    f"{coupling['extrapolation']!r}",
                )
            unknown = [n for n in coupling["order"] if n not in sims]
            if unknown:
                raise ScenarioError(str(where), field, f"order names no component {unknown[0]!r}")
            # the blocks in the package's order, then the LoadSchedule: a block before it
            # holds the load over a step, as it holds the manipulator's value in a direct run
            order: list[str] = list(coupling["order"])
            order += [n for n in system.order() if n not in order]
            for component, target in system.master_inputs:
                manipulators.append(_master_input(system, component, target, where))
                connections = [
                    c
                    for c in connections
                    if not (c.source.block == component and str(c.target) == target)
                ]
            algorithm = make_algorithm(
                coupling["scheme"], order, coupling["extrapolation"], _derivatives(scenario)
            )
        if scenario.load.changes and not system.master_inputs:  # an earlier export
            manipulators.append(LoadJumps(scenario.load.schedule()))
        if scenario.stops_at_standstill:
            stops += [standstill_stop(f"{p}{SHAFTING}") for p in _prefixes(scenario)]
    return Execution(
        sims,
        connections,
        algorithm,
        start=system.start,
        stop=end,
        step=system.step,
        manipulators=manipulators,
        observer=TimeSeriesObserver(),
        parameters={n: c.parameters for n, c in system.components.items()},
        progress=progress,
        stop_conditions=stops,
    )


def _prefixes(scenario: Scenario) -> list[str]:
    """The component-name prefixes of the units: ``[""]``, or ``["unit1_", ...]`` of a plant
    (its package names the blocks ``unit1_Shafting``, :mod:`.plant_ssp`)."""
    if isinstance(scenario, PlantScenario):
        return [f"{n}_" for n in scenario.unit_names]
    return [""]


def _derivatives(scenario: Scenario) -> dict[VariableRef, str]:
    """The unit's derivative pairs, under every unit's prefix."""
    return {
        VariableRef(f"{p}{r.block}", r.variable): d
        for p in _prefixes(scenario)
        for r, d in DERIVATIVE_OUTPUTS.items()
    }


def _master_input(system: SspSystem, component: str, target: str, path: Path) -> Manipulator:
    """The manipulator of a master input: the schedule of the LoadSchedule component's own
    parameters (the LoadSchedule FMU computes the same function)."""
    field = f"{SSD_FILE}: Annotation {COUPLING_ANNOTATION_TYPE} MasterInput {component}"
    comp = system.components.get(component)
    if comp is None:
        raise ScenarioError(str(path), field, f"expected a component, got {component!r}")
    try:
        ref = VariableRef.parse_among(target, system.components)
        table = _load_table(comp.parameters)
    except (ValueError, TypeError) as exc:
        raise ScenarioError(
            str(path), field, f"expected a load schedule and a Block.input target: {exc}"
        ) from None
    return ScheduleManipulator(ref, table)


def _load_table(parameters: Mapping[str, Any]) -> LoadTable:
    """The load table of a LoadSchedule component's parameters: ``change_count`` and the
    elements ``change_time[i]``, ``change_value[i]``, ``change_ramp[i]`` (the String
    ``changes`` of a package of hydrocosim 0.2)."""
    initial = float(parameters.get("initial", 0.0))
    if "changes" in parameters:
        return LoadTable.parse(initial, str(parameters["changes"]))
    count = int(parameters.get("change_count", 0))
    arrays = [
        [float(parameters.get(f"{name}[{i}]", 0.0)) for i in range(1, count + 1)]
        for name in ("change_time", "change_value", "change_ramp")
    ]
    return load_table_of(initial, count, *arrays)


HYDROCOSIM_MODELS = (
    "PenstockTurbine",
    "GovernorServo",
    "Shafting",
    "ElasticPenstockTurbine",
    "LoadSchedule",
    "Waterway",
)
"""Models whose parameters the interface's and the catalogue's ranges describe."""


def check_parameters(system: SspSystem, sims: Mapping[str, FMUSimulator], path: Path) -> None:
    """Every value of a parameter set names a parameter (or input start) of its component's
    FMU, of its type, and lies in the catalogue range for the hydrocosim blocks (substep no
    longer than the step); :class:`ScenarioError` naming the package, the ``.ssv`` and the
    parameter otherwise (before anything is instantiated)."""
    from hydrocosim.fmus.interface import block_problem, parameter_problem
    from hydrocosim.fmus.physics.parameters import number_text

    for name, comp in system.components.items():
        model = sims[name].model
        ours = model.model_name in HYDROCOSIM_MODELS
        for pname, value in comp.parameters.items():
            field = f"{comp.origins.get(pname, f'component {name}')}: parameter {pname}"
            found = model.element(pname) if pname not in model.variables else None
            var = found[0] if found else model.variables.get(pname)
            if var is None or var.causality not in ("parameter", "input"):
                raise ScenarioError(
                    str(path), field, f"expected a parameter of the FMU {model.model_name}"
                )
            kind = "Real" if var.is_real else var.type
            typed = {"Real": float, "Boolean": bool, "String": str}.get(kind, int)
            if not isinstance(value, typed) or (typed is int and isinstance(value, bool)):
                article = "an" if kind[0] in "AEIOU" else "a"
                raise ScenarioError(
                    str(path), field, f"expected {article} {kind} value, got {type(value).__name__}"
                )
            if ours and var.type != "String":  # a String of hydrocosim 0.2: the FMU parses it
                problem = parameter_problem(pname, value)
                step = system.step
                too_long = (
                    pname == "substep"
                    and isinstance(value, float)
                    and step is not None
                    and value > step * (1 + 1e-12)
                )
                if problem is None and too_long:
                    assert step is not None and isinstance(value, float)
                    problem = (
                        f"expected a substep no longer than the step {number_text(step)} s, "
                        f"got {number_text(value)} s"
                    )
                if problem is not None:
                    raise ScenarioError(str(path), field, problem)
        if ours:  # the parameters together, as the FMU's model takes them when it is built
            problem = block_problem(model.model_name, comp.parameters)
            if problem is not None:
                origin = next(iter(set(comp.origins.values())), f"component {name}")
                raise ScenarioError(str(path), f"{origin}: component {name}", problem)


def default_ssp_out_dir(path: Path | str, scenario: dict[str, Any] | None = None) -> Path:
    """``results/<the package's name without .ssp>``, by the rule of ``hydrocosim run`` for a
    scenario file (:func:`~hydrocosim.unit.result_paths.default_out_dir`): its path below the
    nearest folder named ``scenarios``, else its file name. ``scenario`` is unused (kept for
    callers that pass the package's annotation)."""
    rel = Path(scenario_name(path) or Path(path).name)
    return Path("results") / rel.with_name(Path(rel.name).stem)


def package_digest(path: Path) -> str:
    """The SHA-256 of what a package holds: the name, size and CRC-32 of each member (read
    from the zip's directory, without reading the members), so that a result folder knows the
    package it came from (:func:`~hydrocosim.results._same_owner`)."""
    import hashlib
    import zipfile

    digest = hashlib.sha256()
    with contextlib.suppress(OSError, zipfile.BadZipFile), zipfile.ZipFile(path) as z:
        for info in z.infolist():
            digest.update(f"{info.filename}\0{info.file_size}\0{info.CRC}\n".encode())
    return digest.hexdigest()


def run_ssp(
    path: Path | str,
    out_dir: Path | None = None,
    *,
    progress: ProgressCallback | None = None,
    plots: bool = True,
    write: bool = True,
    algorithm: CouplingAlgorithm | None = None,
    overrides: Mapping[str, Any] | None = None,
    force: bool = False,
) -> RunOutput:
    """Run an SSP package with the master and write its results like ``hydrocosim run``
    (the output folder checked, locked and written as a whole, as there).

    ``overrides`` accepts ``scenario.end_time`` only (a shorter or longer run). Metrics need
    the hydrocosim scenario annotation (packages from ``hydrocosim export``); without it the
    summary holds only ``ssp``, ``complete`` and ``error``, :attr:`RunOutput.scenario` is
    ``None`` and only the results files are written (default folder ``results/ssp/<stem>``).
    """
    path = Path(path)
    system = read_ssp(path)
    stop = None
    origins = origins_of(overrides)
    for key, value in (overrides or {}).items():
        if key != "scenario.end_time":
            where, label = origins.get(key, ("command line", key))
            raise ScenarioError(
                where, label, "an SSP run takes only the end time (--end, end_time) as an override"
            )
        stop = float(value)
        check_experiment(system, path, stop)
        system.stop = stop
    scenario = _annotation_scenario(system, path)
    writer: results_io.ResultFolder | None = None
    if write:
        folder = (
            Path(out_dir) if out_dir is not None else default_ssp_out_dir(path, system.scenario)
        )
        writer = results_io.ResultFolder(
            folder,
            owner={
                "scenario": scenario_name(path),
                "case": scenario.scenario.case if scenario else None,
                "sha256": package_digest(path),
            },
            force=force,
            option="out",
            inputs=[path],
        )
        writer.open()
    pending = Pending()
    try:
        with ssp_temp_dir() as tmp:
            files = extract_fmus(path, tmp)
            execution = ssp_execution(system, files, algorithm, progress, stop, path)
            try:  # in a child process: an FMU that kills its host or hangs ends only it
                result = run_isolated(execution, Path(tmp) / "run")
            except ModelError as exc:  # the FMU named by the package's member
                message = str(exc)
                for name, f in files.items():
                    message = message.replace(str(f), f"{path}: {system.components[name].source}")
                raise ModelError(message) from exc
        column: Callable[[str], str] = str
        if isinstance(scenario, PlantScenario):  # the blocks as the plant's run names them
            from .plant_ssp import block_column

            column = block_column(scenario)
            result.frame = result.frame.rename(columns=column)
        summary: dict[str, Any] = {
            "ssp": path.name,
            "complete": result.complete,
            "error": result.message,
        }
        if scenario is not None:
            summary = summarizer(scenario)(
                result.frame,
                scenario,
                result.complete,
                result.message,
                path.name,
                result.end_reason,
            )
        out = RunOutput(scenario, path, result, summary, None)
        if writer is not None:
            meta = {
                "ssp": path.name,
                "scenario": system.scenario,
                "versions": results_io.package_versions(),
                "units": {
                    "time": "s",
                    **{
                        column(f"{n}.{v}"): s.model.variables[v].unit
                        for n, s in execution.simulators.items()
                        for v in s.output_names
                    },
                },
                "complete": result.complete,
                "error": result.message,
                "steps_done": result.steps_done,
                "n_steps": result.n_steps,
                "overrides": override_record(overrides),
                "result_set": writer.owner,
            }
            pending = commit_run_files(writer, out, meta, plots)
    finally:
        if writer is not None:
            writer.close()
    pending.reraise()
    return out
