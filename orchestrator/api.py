"""The Python API: what the ``hydrocosim`` command line does, as functions (:func:`run`,
:func:`suite`, :func:`steps`, :func:`export`, :func:`build`, :func:`turbine_fit`).

Each function takes a scenario file or a :class:`~hydrocosim.unit.scenario.Scenario` built in
code, applies overrides given as keywords, and returns a result object. Nothing is written to
disk unless an output folder or file is given.

>>> import hydrocosim
>>> out = hydrocosim.run("scenarios/load/decrease-5.toml", step=0.005, T_w=1.0)  # doctest: +SKIP
>>> out.frame["Shafting.speed"].max(), out.record["settled_amplitude"]  # doctest: +SKIP

Keyword overrides: ``step``, ``scheme``, ``extrapolation``, ``order`` (``[coupling]``),
``end_time``, ``parameter_set``, ``stop_at_standstill`` (``[scenario]``), ``fmus`` (the FMU
kind, ``"pythonfmu"`` or ``"native"``), ``fmi`` and ``waterway`` (``[fmus]``), and any model
parameter of the catalogue (``T_w=2.0``) or FMU parameter (``substep``,
``start_on_rated_orbit``; ``surge_tank``, ``moc_step`` of the elastic penstock) for
``[parameters]``. Any other field: ``overrides={"output.interval":
0.1}`` (dotted names, as in the scenario file).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from .cosim.execution import ProgressCallback
from .errors import ModelError, ScenarioError
from .overrides import FMU_PARAMETERS as FMU_PARAMETERS  # re-exported: the API's keywords
from .overrides import SHORT_OVERRIDES as SHORT_OVERRIDES
from .overrides import dotted_overrides as dotted_overrides
from .phases import BUILD_FMUS, PLOTS, phase
from .unit.runner import RunOutput, run_scenario
from .unit.scenario import ScenarioLike

if TYPE_CHECKING:
    from .unit.turbine_report import FitOutput


def run(
    scenario: ScenarioLike,
    *,
    out: Path | str | None = None,
    plots: bool = True,
    monolithic: bool = False,
    progress: ProgressCallback | None = None,
    fmu_paths: Mapping[str, Path] | None = None,
    overrides: Mapping[str, Any] | None = None,
    parameters: Mapping[str, float] | None = None,
    force: bool = False,
    **keywords: Any,
) -> RunOutput:
    """Run one scenario: the co-simulation of its FMUs, or with ``monolithic`` the monolithic
    reference (scipy DOP853 over the same physics); or an SSP package (``*.ssp``) with the
    master, as ``hydrocosim run x.ssp`` does (:func:`hydrocosim.interop.run.run_ssp`).

    Parameters
    ----------
    scenario : a scenario file (TOML), an SSP package (``*.ssp``: its own FMUs, the only
        override ``end_time``; not ``monolithic`` nor ``fmu_paths``) or a
        :class:`~hydrocosim.unit.scenario.Scenario`
    out : folder to write ``results.csv``, ``results.json``, ``results.parquet``,
        ``summary.json`` and the plots into; nothing is written if ``None``. The folder is
        checked and locked before anything runs and written as a whole: the new set replaces
        the old one in one rename once it is complete on disk; an incomplete run (failure,
        interrupt) moves a folder's earlier set aside to ``<out>.previous``
        (:class:`~hydrocosim.results.ResultFolder`)
    plots : write the PNG plots (with ``out``)
    monolithic : solve with the monolithic reference instead
    progress : ``progress(k, n_steps)``, called now and then during the run
    fmu_paths : an FMU file per block, used instead of the built ones
    overrides : dotted scenario fields, e.g. ``{"output.interval": 0.1}``
    parameters : model parameters of the catalogue and FMU parameters (``[parameters]``), e.g.
        ``{"T_w": 2.0, "k_p": 2.5}``: names and values checked (the catalogue's ranges) before
        anything runs, as are the same given as keywords
    force : replace an ``out`` folder that holds another scenario's results (without it,
        :class:`~hydrocosim.results.OutputError`, exit status 2 on the command line), and run
        past the cost and step-stability guards (:mod:`hydrocosim.unit.guards`)
    **keywords : overrides by name, e.g. ``step=0.005, T_w=2.0, fmus="native"``

    Returns
    -------
    RunOutput
        ``.frame`` (pandas), ``.summary`` (every metric), ``.record`` (the ``--json`` record),
        ``.complete``, ``.error``, ``.files``.
    """
    if isinstance(scenario, str | Path) and Path(scenario).suffix.lower() == ".ssp":
        return _run_package(
            Path(scenario),
            out,
            plots,
            monolithic,
            progress,
            fmu_paths,
            force,
            dotted_overrides(keywords, overrides, parameters),
        )
    return run_scenario(
        scenario,
        dotted_overrides(keywords, overrides, parameters),
        Path(out) if out is not None else None,
        fmu_paths=fmu_paths,
        progress=progress,
        plots=plots,
        write=out is not None,
        monolithic=monolithic,
        force=force,
    )


def _run_package(
    package: Path,
    out: Path | str | None,
    plots: bool,
    monolithic: bool,
    progress: ProgressCallback | None,
    fmu_paths: Mapping[str, Path] | None,
    force: bool,
    overrides: Mapping[str, Any],
) -> RunOutput:
    """:func:`run` of an SSP package: the master over the package's own FMUs."""
    from .interop.run import run_ssp

    if monolithic:
        raise ScenarioError(str(package), "monolithic", "expected a scenario file, not a package")
    if fmu_paths:
        raise ScenarioError(str(package), "fmu_paths", "a package runs the FMUs it holds")
    return run_ssp(
        package,
        Path(out) if out is not None else None,
        progress=progress,
        plots=plots,
        write=out is not None,
        overrides=overrides,
        force=force,
    )


@dataclass
class SuiteResult:
    """The runs of a suite, in file order, and the comparison tables beside the paper."""

    summaries: list[dict[str, Any]]
    """One summary per scenario (a stub with ``error`` for bad input)."""
    files: dict[str, Path] = field(default_factory=dict)
    """Suite tables and figures written (with ``out``)."""

    @property
    def records(self) -> list[dict[str, Any]]:
        """The ``--json`` records."""
        from .unit.suite import records

        return records(self.summaries)

    @property
    def closure(self) -> pd.DataFrame:
        """Closure-law cases: maxima beside the paper's, guarantee verdicts."""
        from .unit.suite import closure_table

        return closure_table(self.summaries)

    @property
    def load(self) -> pd.DataFrame:
        """Steady and load-step cases: rotor amplitudes beside the paper's."""
        from .unit.suite import load_table

        return load_table(self.summaries)

    @property
    def rejections(self) -> pd.DataFrame:
        """Cases with amplitude windows (Fig. 3)."""
        from .unit.suite import window_table

        return window_table(self.summaries)

    @property
    def waterways(self) -> pd.DataFrame:
        """Rigid against elastic waterway per case run with both (empty otherwise)."""
        from .unit.suite import waterway_table

        return waterway_table(self.summaries)

    @property
    def plants(self) -> pd.DataFrame:
        """Plants of several units: a row per unit, with the surge tank (empty without)."""
        from .unit.plant_summary import plant_table

        return plant_table(self.records)

    @property
    def exit_code(self) -> int:
        """0 all complete, 1 a run stopped early, 2 bad input in a scenario."""
        from .unit.suite import suite_exit_code

        return suite_exit_code(self.summaries)


def suite(
    scenarios: Path | str | Sequence[Path | str] = "scenarios",
    *,
    out: Path | str | None = None,
    jobs: int = 1,
    plots: bool = True,
    on_done: Callable[[dict[str, Any]], None] | None = None,
    overrides: Mapping[str, Any] | None = None,
    force: bool = False,
    root: Path | str | None = None,
    **keywords: Any,
) -> SuiteResult:
    """Run every scenario of the folders or files given (folders searched recursively), in
    ``jobs`` processes.

    With ``out`` each run's results go where :func:`run` would put them under ``out``:
    ``out/<the scenario's path below the nearest folder named scenarios, without .toml>/``
    (``scenarios/closure/fit5/case-1.1.toml`` -> ``out/closure/fit5/case-1.1/``; for a file
    outside any such folder, its path below ``root``), and the tables, figures and
    ``report.html`` to ``out/suite/``; every folder is checked before the first run, as in
    :func:`run` (``force`` as there). ``root`` is the folder the results tree mirrors for
    files outside a ``scenarios`` folder (default: the folder given, or the files' deepest
    common folder). Keyword overrides as for :func:`run` apply to every scenario.
    """
    from .unit import suite as suite_module

    paths, mirrored = suite_module.collect(scenarios)
    out_root = Path(out) if out is not None else None
    summaries = suite_module.run_suite(
        paths,
        dotted_overrides(keywords, overrides),
        out_root,
        jobs,
        plots=plots,
        on_done=on_done,
        root=Path(root) if root is not None else mirrored,
        force=force,
    )
    result = SuiteResult(summaries)
    if out_root is not None:
        result.files = suite_module.write_outputs(
            summaries, out_root / suite_module.TABLES_FOLDER, plots
        )
    return result


@dataclass
class StepStudy:
    """A coupling step-size study against the monolithic reference."""

    rows: list[Any]
    """One :class:`~hydrocosim.unit.steps.StepRow` per (scheme, step), and per (scheme,
    tolerance) with adaptive steps."""
    orders: dict[str, float | None]
    """Observed order of the speed error per scheme."""
    reference_wall_s: float
    """Wall time of the monolithic reference [s]."""
    files: dict[str, Path] = field(default_factory=dict)
    """Table and plots written (with ``out``)."""

    @property
    def frame(self) -> pd.DataFrame:
        """The rows as a DataFrame."""
        from .unit.steps import rows_frame

        return rows_frame(self.rows)


def steps(
    scenario: ScenarioLike,
    steps: Sequence[float] | str = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05),
    *,
    schemes: Sequence[str] | None = None,
    rtols: Sequence[float] | None = None,
    out: Path | str | None = None,
    plots: bool = True,
    progress: bool = False,
    overrides: Mapping[str, Any] | None = None,
    **keywords: Any,
) -> StepStudy:
    """Run ``scenario`` at every communication step [s] (or ``"1,2,5,10ms"``) and scheme
    (default all: jacobi, gauss-seidel, each with and without extrapolation), and with adaptive
    steps at each relative tolerance of ``rtols`` (default 1e-2, 1e-3, 1e-4; ``()`` for none)
    for the schemes with extrapolation; compare with the monolithic reference; with ``out``
    write ``steps.csv`` and the log-log plots (the folder checked, locked and written as a
    whole, as in :func:`run`)."""
    from .results import ResultFolder, atomic_write
    from .unit import steps as steps_module

    if isinstance(steps, str):
        try:
            step_list = steps_module.parse_steps(steps)
        except ValueError as exc:
            raise ScenarioError("steps", "steps", str(exc)) from None
    else:
        step_list = sorted(float(s) for s in steps)
    writer = None
    if out is not None:  # checked and locked before the first run
        writer = ResultFolder(Path(out), files=("steps.csv",), option="out")
        writer.open()
    try:
        rows, orders, ref_wall = steps_module.run_study(
            scenario,
            step_list,
            list(schemes) if schemes is not None else list(steps_module.SCHEMES),
            progress=progress,
            overrides=dotted_overrides(keywords, overrides),
            rtols=steps_module.DEFAULT_RTOLS if rtols is None else tuple(rtols),
        )
        study = StepStudy(rows, orders, ref_wall)
        if writer is not None:
            frame = study.frame
            staged = {
                "steps.csv": atomic_write(
                    writer.path("steps.csv"), lambda p: frame.to_csv(p, index=False)
                )
            }
            if plots:
                from .unit.scenario import Scenario

                title = (
                    f"Coupling step study: case {scenario.scenario.case}"
                    if isinstance(scenario, Scenario)
                    else f"Coupling step study: {Path(scenario).name}"
                )
                with phase(PLOTS, "plots of the step-size study"):
                    staged.update(steps_module.plot_study(rows, writer.staging, title))
            writer.commit(all(r.complete for r in rows))
            study.files.update({k: writer.final(p) for k, p in staged.items()})
    finally:
        if writer is not None:
            writer.close()
    return study


def export(
    scenario: ScenarioLike,
    output: Path | str,
    *,
    fmu_paths: Mapping[str, Path] | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keywords: Any,
) -> Path:
    """Write the scenario's coupled system as an SSP 1.0 package at ``output``: its FMUs
    (of the scenario's kind), connections, parameter sets and step. ``output`` is checked
    before anything is built: not the scenario itself nor one of its FMUs, not a folder."""
    from .interop.ssp import export_ssp

    return export_ssp(scenario, output, dotted_overrides(keywords, overrides), fmu_paths)


def build(
    out: Path | str | None = None, *, kind: str = "pythonfmu", fmi: int = 2
) -> dict[str, Path]:
    """Build the FMUs of ``kind`` (``"pythonfmu"`` or ``"native"``) as FMI ``fmi`` (2 or 3)
    into ``out`` (default: the per-user cache); returns the paths by model name."""
    folder = Path(out) if out is not None else None
    if kind == "pythonfmu":
        from hydrocosim.fmus.build import build_fmus

        with phase(BUILD_FMUS, f"pythonfmu FMUs, FMI {fmi}.0"):
            return build_fmus(folder, fmi_version=fmi)
    if kind == "native":
        from .unit.fmu_sets import built_fmus

        if folder is None:
            return built_fmus("native", fmi)
        from hydrocosim.fmus.native.build import NativeBuildError, build_native_fmus

        try:
            with phase(BUILD_FMUS, f"native FMUs, FMI {fmi}.0"):
                return build_native_fmus(folder, fmi_version=fmi)
        except NativeBuildError as exc:
            raise ModelError(f"cannot build the native FMUs: {exc}") from None
    raise ScenarioError("build", "kind", f"expected 'pythonfmu' or 'native', got {kind!r}")


def turbine_fit(
    characteristic: Path | str | pd.DataFrame,
    output: Path | str | None = None,
    *,
    regions: tuple[float, float] | str = "auto:3",
    rated: Path | str | None = None,
    base: str = "table1",
    description: str | None = None,
    report: Path | str | None = None,
    plots: bool = True,
) -> FitOutput:
    """Fit the surface-cluster turbine (the coefficients of Eq. 2) to a runner's
    characteristic, the paper's method (docs/turbine.md): ``hydrocosim turbine fit``.

    ``characteristic`` is a CSV file, per unit of the rated point (``opening, speed, head,
    flow, torque``) or unit quantities (``opening, n11, Q11, M11`` with ``D``, ``n_r``, ``H_r``
    in ``rated``, default the ``.toml`` of the same name beside it), or a per-unit DataFrame.
    ``regions`` is ``(y_b1, y_b2)``, ``"0.6,0.85"`` or ``"auto:3"`` (chosen by the fit). With
    ``output`` (``*.toml``) the parameter set file is written (on top of the bundled set
    ``base``) and the report into ``report`` (default the folder ``<output stem>-fit`` beside
    it); nothing is written otherwise. Bad input is a :class:`ScenarioError` (exit 2) naming
    the file, the row and the column, or the keyword."""
    from hydrocosim.fmus.physics.parameters import parameter_set_names

    from .results import OutputError, check_output_file, check_output_folder
    from .unit.runner_table import per_unit_table, read_runner_table
    from .unit.turbine_fit import fit_surface_cluster, parse_regions
    from .unit.turbine_report import FitOutput, write_report, write_text

    if isinstance(regions, str):
        try:
            regions = parse_regions(regions)
        except ValueError as exc:
            raise ScenarioError("keyword argument", "regions", str(exc)) from None
    if base not in parameter_set_names():
        raise ScenarioError(
            "keyword argument", "base", f"expected one of {', '.join(parameter_set_names())}"
        )
    inputs = [] if isinstance(characteristic, pd.DataFrame) else [Path(characteristic)]
    out = None if output is None else Path(output)
    folder = None if report is None else Path(report)
    if out is not None:
        if out.suffix.lower() != ".toml":
            raise OutputError(str(out), "output", "expected a parameter set file name *.toml")
        check_output_file(out, "output", inputs=inputs)
        folder = folder or out.with_name(out.stem + "-fit")
    if folder is not None:
        check_output_folder(folder, "report", inputs=inputs if out is None else [*inputs, out])
    if isinstance(characteristic, pd.DataFrame):
        table = per_unit_table(characteristic)
    else:
        table = read_runner_table(characteristic, rated)
    fit = fit_surface_cluster(table, regions)
    if out is not None:
        write_text(out, fit.parameter_set_text(base, description))
    files = write_report(fit, folder, plots) if folder is not None else {}
    return FitOutput(fit, out, files)
