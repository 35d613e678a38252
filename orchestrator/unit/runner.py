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

from .. import results as results_io
from ..cosim.execution import Execution, ProgressCallback, RunResult
from ..cosim.fmu_simulator import FMUSimulator
from ..cosim.watchdog import GRACE_S, Watchdog, abandon_files, busy_simulator
from ..errors import (
    FMUError,
    RunInterrupted,
    ScenarioError,
)
from ..phases import PLOTS, phase
from ..signals import Pending, deferred_interrupts
from .fmu_sets import resolve_fmu_paths
from .guards import check_run
from .result_paths import (  # re-exported: where results go is part of a run
    default_out_dir,
    override_record,
    run_owner,
    scenario_digest,
    scenario_name,
)
from .scenario import Scenario, ScenarioLike, blame, origins_of, resolve_scenario
from .summary import record, summarize
from .unit_execution import CHOICES as CHOICES  # re-exported: the run's model chain
from .unit_execution import MANAGED_PARAMETERS as MANAGED_PARAMETERS
from .unit_execution import SimulatorFactory as SimulatorFactory
from .unit_execution import _name
from .unit_execution import block_parameters as block_parameters
from .unit_execution import build_execution as build_execution
from .unit_execution import catalogue_blocks as catalogue_blocks
from .unit_execution import check_output_variables as check_output_variables
from .unit_execution import load_unit as load_unit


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
