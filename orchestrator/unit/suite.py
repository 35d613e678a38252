"""Run many scenarios (``hydrocosim suite``): discovery, parallel runs, the comparison table
beside the paper's values and the Fig. 13 comparison figure.

Each scenario's results go where ``hydrocosim run`` puts them: ``<out>/<its path below the
nearest folder named scenarios (else below the folder given), without .toml>/`` (with
``-elastic`` appended for the elastic waterway): the results tree mirrors the scenario tree, so
two files of the same name in two folders never share an output folder. Every output folder is
checked before the first run."""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import partial
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import EXIT_BAD_INPUT, EXIT_OK, EXIT_RUN_FAILURE, HydrocosimError, ScenarioError
from .result_paths import TABLES_FOLDER as TABLES_FOLDER
from .suite_tables import ELASTIC_SUFFIX as ELASTIC_SUFFIX
from .suite_tables import closure_table as closure_table
from .suite_tables import format_table as format_table
from .suite_tables import load_table as load_table
from .suite_tables import waterway_table as waterway_table
from .suite_tables import window_table as window_table
from .summary import RECORD_KEYS, record


def discover(folder: Path) -> list[Path]:
    """Every ``*.toml`` scenario under ``folder``, recursively, sorted."""
    folder = Path(folder)
    if folder.is_file():
        return [folder]
    return sorted(p for p in folder.rglob("*.toml") if p.is_file())


def collect(items: Path | str | Sequence[Path | str]) -> tuple[list[Path], Path]:
    """The scenarios of a suite and the folder its results tree mirrors, from the folders
    and files given (the one place the suite's discovery is made: ``hydrocosim suite`` and
    :func:`hydrocosim.suite` call it). Each folder is searched recursively (:func:`discover`);
    a file is taken as it is; a scenario named twice runs once. The folder mirrored is the
    folder given (a file's own folder), or for several their files' deepest common folder.
    :class:`ScenarioError` for an item without scenarios."""
    given = [Path(items)] if isinstance(items, str | Path) else [Path(i) for i in items]
    paths: list[Path] = []
    for item in given:
        found = discover(item)
        if not found:
            raise ScenarioError(str(item), "(folder)", "expected scenario files (*.toml)")
        paths.extend(p for p in found if p not in paths)
    if not paths:
        raise ScenarioError("suite", "(folder)", "expected scenario files (*.toml)")
    if len(given) == 1:
        root = given[0].parent if given[0].is_file() else given[0]
    else:
        root = scenario_root(paths)
    return paths, root


def scenario_root(paths: Sequence[Path]) -> Path:
    """The folder the scenario files are named relative to: their deepest common folder."""
    parents = [str(Path(p).resolve().parent) for p in paths]
    return Path(os.path.commonpath(parents)) if parents else Path.cwd()


def case_out_dirs(paths: Sequence[Path], out_root: Path, root: Path | None = None) -> list[Path]:
    """The output folder of each scenario: ``out_root`` / its name without the suffix
    (:func:`~hydrocosim.unit.result_paths.scenario_name`: its path below the nearest folder
    named ``scenarios``, else below ``root``, default :func:`scenario_root`), as ``hydrocosim
    run`` puts it. :class:`ScenarioError` if two scenarios would share a folder, or one would
    fall in the tables folder."""
    from .result_paths import scenario_name

    root = Path(root).resolve() if root is not None else scenario_root(paths)
    seen: dict[Path, Path] = {}
    out = []
    for p in paths:
        rel = Path(scenario_name(p, root) or Path(p).name)
        folder = Path(out_root) / rel.with_name(Path(rel.name).stem)
        if folder in seen:
            raise ScenarioError(
                str(p),
                "(output folder)",
                f"expected a scenario of its own: its results would go to {folder}, as those of "
                f"{seen[folder]}",
            )
        if rel.parts and rel.parts[0] == TABLES_FOLDER:
            raise ScenarioError(
                str(p),
                "(output folder)",
                f"expected no scenario folder named {TABLES_FOLDER!r} at the top: "
                f"{Path(out_root) / TABLES_FOLDER} holds the suite tables",
            )
        seen[folder] = Path(p)
        out.append(folder)
    return out


def run_case(
    path: Path,
    overrides: Mapping[str, Any],
    out_dir: Path | None,
    fmu_paths: Mapping[str, Path] | None,
    plots: bool,
    root: Path | None = None,
    force: bool = False,
) -> dict[str, Any]:
    """Run one scenario and return its summary (results written into ``out_dir`` unless it
    is ``None``; the scenario named relative to ``root``); bad input gives a stub summary with
    ``bad_input = True`` instead of raising (so the other cases still run)."""
    from .result_paths import scenario_name
    from .runner import run_scenario

    try:
        out = run_scenario(
            path,
            overrides,
            out_dir,
            fmu_paths=fmu_paths,
            plots=plots,
            write=out_dir is not None,
            scenario_root=root,
            force=force,
        )
        summary = dict(out.summary)
        summary["out_dir"] = None if out.out_dir is None else str(out.out_dir)
        summary["bad_input"] = False
        return summary
    except HydrocosimError as exc:
        stub: dict[str, Any] = {k: None for k in RECORD_KEYS}
        stub.update(
            case=Path(path).stem,
            complete=False,
            scenario=scenario_name(Path(path), root),
            error=str(exc),
            bad_input=exc.exit_code == EXIT_BAD_INPUT,
            paper={},
        )
        return stub


def run_suite(
    paths: Sequence[Path],
    overrides: Mapping[str, Any] | None = None,
    out_root: Path | None = Path("results"),
    jobs: int = 1,
    fmu_paths: Mapping[str, Path] | None = None,
    plots: bool = True,
    on_done: Callable[[dict[str, Any]], None] | None = None,
    root: Path | None = None,
    force: bool = False,
) -> list[dict[str, Any]]:
    """Run every scenario (in ``jobs`` worker processes when > 1); summaries in path order.
    Results go under ``out_root`` (nothing is written if it is ``None``), in the folders of
    :func:`case_out_dirs` (scenarios named relative to ``root``), each checked before the
    first run starts (:class:`~hydrocosim.results.OutputError`: exit 2, nothing runs)."""
    from ..results import ResultFolder
    from .fmu_sets import prepare
    from .result_paths import run_owner, scenario_digest, scenario_name
    from .scenario import Overrides, load_scenario

    root = Path(root) if root is not None else scenario_root(paths)
    out_dirs: list[Path | None] = [None] * len(paths)
    if out_root is not None:
        out_dirs = list(case_out_dirs(paths, Path(out_root), root))
        ResultFolder(Path(out_root) / TABLES_FOLDER, files=TABLE_FILES, option="out").check()
        for i, p in enumerate(paths):
            try:
                scenario = load_scenario(p, overrides)
            except HydrocosimError:  # bad input: reported by its own run
                continue
            d = out_dirs[i]
            assert d is not None
            if scenario.fmus.waterway == "elastic":  # a rigid and an elastic run of one file
                d = out_dirs[i] = d.with_name(d.name + ELASTIC_SUFFIX)
            owner = run_owner(scenario, scenario_name(Path(p), root), scenario_digest(Path(p)))
            ResultFolder(d, owner=owner, force=force, option="out", inputs=[Path(p)]).check()
    overrides = Overrides(overrides)  # keeps where each came from
    if fmu_paths is None:  # build every kind the scenarios need once, before workers start
        scenarios, files = [], []
        for p in paths:
            with contextlib.suppress(HydrocosimError):  # bad input: reported by its own run
                scenarios.append(load_scenario(p, overrides))
                files.append(Path(p))
        prepare(scenarios, files)
    given = dict(fmu_paths) if fmu_paths is not None else None
    args = [
        (Path(p), overrides, d, given, plots, root, force)
        for p, d in zip(paths, out_dirs, strict=True)
    ]
    results: dict[int, dict[str, Any]] = {}
    if jobs <= 1:
        for i, a in enumerate(args):
            results[i] = run_case(*a)
            if on_done:
                on_done(results[i])
    else:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = {pool.submit(run_case, *a): i for i, a in enumerate(args)}
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                if on_done:
                    on_done(results[futures[fut]])
    return [results[i] for i in range(len(args))]


def suite_exit_code(summaries: Sequence[dict[str, Any]]) -> int:
    """2 if any scenario was bad input, else 1 if any run stopped early, else 0."""
    if any(s.get("bad_input") for s in summaries):
        return EXIT_BAD_INPUT
    if any(not s.get("complete") for s in summaries):
        return EXIT_RUN_FAILURE
    return EXIT_OK


def records(summaries: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Machine-readable records of the suite (``--json``)."""
    return [record(s) for s in summaries]


TABLE_FILES = (
    "closure.csv",
    "load.csv",
    "rejections.csv",
    "waterways.csv",
    "plants.csv",
    "suite.json",
    "report.html",
)
"""The files of the suite folder (besides its ``*.png`` figures): the tables, the records and
versions (``suite.json``) and the report made from them (``report.html``)."""


def _table_csv(table: pd.DataFrame, path: Path) -> None:
    table.to_csv(path, index=False)


def write_outputs(
    summaries: Sequence[dict[str, Any]], out_dir: Path, plots: bool = True
) -> dict[str, Path]:
    """Write the suite tables (``closure.csv``, ``load.csv``, ``rejections.csv``,
    ``waterways.csv`` when cases ran with both waterways, ``plants.csv`` when plants ran),
    figures (``comparison.png``, ``rejections.png``), records (``suite.json``) and
    ``report.html`` into ``out_dir``, as a whole (:class:`~hydrocosim.results.ResultFolder`);
    returns the files by name."""
    from ..results import ResultFolder

    with ResultFolder(out_dir, files=TABLE_FILES, option="out") as folder:
        files = _write_tables(summaries, folder.staging, plots)
        folder.commit(True)
        return {name: folder.final(p) for name, p in files.items()}


def _write_tables(
    summaries: Sequence[dict[str, Any]], out_dir: Path, plots: bool
) -> dict[str, Path]:
    from ..results import atomic_write
    from .plotting import plot_comparison, plot_windows, save_figure

    files: dict[str, Path] = {}
    closure, load, windows = (
        closure_table(summaries),
        load_table(summaries),
        window_table(summaries),
    )
    for name, table in (("closure.csv", closure), ("load.csv", load), ("rejections.csv", windows)):
        files[name] = atomic_write(out_dir / name, partial(_table_csv, table))
    from .plant_summary import plant_table

    plants = plant_table(records(summaries))
    if not plants.empty:  # plants of several units (docs/plant.md)
        files["plants.csv"] = atomic_write(out_dir / "plants.csv", partial(_table_csv, plants))
    waterways = waterway_table(summaries)
    if not waterways.empty:  # both waterways were run
        files["waterways.csv"] = atomic_write(
            out_dir / "waterways.csv", lambda p: waterways.to_csv(p, index=False)
        )
    if plots and not closure.empty:
        files["comparison.png"] = save_figure(
            plot_comparison(summaries), out_dir / "comparison.png"
        )
    if plots and not windows.empty:
        files["rejections.png"] = save_figure(plot_windows(summaries), out_dir / "rejections.png")
    from ..results import package_versions, write_json
    from .report import REPORT, SUITE_RECORDS, write_report

    data = {"records": records(summaries), "versions": package_versions()}
    files[SUITE_RECORDS] = write_json(out_dir / SUITE_RECORDS, data)
    files[REPORT] = write_report(out_dir)
    return files
