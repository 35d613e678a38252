"""Run many scenarios (``hydrocosim suite``): discovery, parallel runs, the comparison table
beside the paper's values and the Fig. 13 comparison figure.

Each scenario's results go where ``hydrocosim run`` puts them: ``<out>/<its path below the
nearest folder named scenarios (else below the folder given), without .toml>/`` (with
``-elastic`` appended for the elastic waterway): the results tree mirrors the scenario tree, so
two files of the same name in two folders never share an output folder. Every output folder is
checked before the first run."""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import partial
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import EXIT_BAD_INPUT, EXIT_OK, EXIT_RUN_FAILURE, HydrocosimError, ScenarioError
from .metrics import round_half_up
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


TABLES_FOLDER = "suite"
"""Sub-folder of the results root with the suite's tables and figures."""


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


def _pct(sim: float | None, ref: float | None) -> float | None:
    if sim is None or ref is None or ref == 0:
        return None
    return 100.0 * (sim - ref) / ref


def _verdict(v: bool | None) -> str:
    return "-" if v is None else ("pass" if v else "FAIL")


def closure_table(summaries: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Closure-law cases: simulated maxima beside the paper's, errors in %, verdicts."""
    rows = []
    for s in summaries:
        if s.get("closing_time") is None:
            continue
        p = s.get("paper", {})
        rows.append(
            {
                "case": s["case"],
                "set": s["parameter_set"],
                "X_max": s.get("speed_max"),
                "X_paper": p.get("speed_max"),
                "dX_%": _pct(s.get("speed_max"), p.get("speed_max")),
                "t_X": s.get("speed_max_time"),
                "t_X_paper": p.get("speed_max_time"),
                "H_max": s.get("head_max"),
                "H_paper": p.get("head_max"),
                "dH_%": _pct(s.get("head_max"), p.get("head_max")),
                "t_H": s.get("head_max_time"),
                "t_H_paper": p.get("head_max_time"),
                "x1_mm": s.get("rotor_x_max_mm"),
                "x1_paper": p.get("rotor_x_max_mm"),
                "y1_mm": s.get("rotor_y_max_mm"),
                "y1_paper": p.get("rotor_y_max_mm"),
                "r2_mm": s.get("runner_radial_max_mm"),
                "verdict": _verdict(s.get("guarantee_pass")),
                "verdict_paper": _verdict(p.get("guarantee_pass")),
                "complete": s.get("complete"),
            }
        )
    return pd.DataFrame(rows)


def load_table(summaries: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Steady and load-step cases: rotor amplitudes [mm] beside the paper's."""
    rows = []
    for s in summaries:
        if s.get("closing_time") is not None or s.get("case") is None or "paper" not in s:
            continue
        if s.get("units"):  # a plant: its own table (plant_table)
            continue
        if s.get("bad_input"):
            continue
        p = s.get("paper", {})
        sc = s.get("settled_change_x")
        rows.append(
            {
                "case": s["case"],
                "file": Path(s["scenario"]).stem if s.get("scenario") else None,
                "set": s["parameter_set"],
                "x1_max_mm": s.get("rotor_x_max_mm"),
                "x1_paper": p.get("rotor_x_max_mm"),
                "y1_max_mm": s.get("rotor_y_max_mm"),
                "y1_paper": p.get("rotor_y_max_mm"),
                "settled_x1_mm": s.get("settled_x_max_mm"),
                "settled_paper": p.get("settled_x_mm"),
                "settled_dx_%": None if sc is None else 100.0 * sc,
                "settled_dx_paper_%": (
                    None if p.get("settled_change_x") is None else 100.0 * p["settled_change_x"]
                ),
                "t_resp": s.get("response_time"),
                "t_resp_paper": p.get("response_time"),
                "complete": s.get("complete"),
            }
        )
    return pd.DataFrame(rows)


def window_table(summaries: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Cases with ``[metrics] windows`` (the Fig. 3 rejections): rotor amplitudes [mm] per
    window in x and y, beside the paper's steady values, and the validity verdict."""
    rows = []
    for s in summaries:
        names = [
            k[len("window_") : -len("_x_max_mm")]
            for k in s
            if k.startswith("window_") and k.endswith("_x_max_mm")
        ]
        if not names:
            continue
        p = s.get("paper", {})
        row: dict[str, Any] = {"case": s["case"], "set": s["parameter_set"]}
        for n in names:
            row[f"{n}_x"] = s.get(f"window_{n}_x_max_mm")
            row[f"{n}_y"] = s.get(f"window_{n}_y_max_mm")
        row["steady_x_paper"] = p.get("steady_x_mm")
        row["steady_y_paper"] = p.get("steady_y_mm")
        warnings = s.get("validity_warnings") or []
        row["valid"] = "yes" if not warnings else f"no ({len(warnings)} limit"
        if warnings:
            row["valid"] += "s)" if len(warnings) > 1 else ")"
        row["complete"] = s.get("complete")
        rows.append(row)
    return pd.DataFrame(rows)


ELASTIC_SUFFIX = "-elastic"
"""Parameter sets named ``<set>-elastic`` are ``<set>`` for the elastic waterway's files."""


def _rises(s: dict[str, Any]) -> tuple[float | None, float | None]:
    """(speed rise, head rise) of a summary [pu]: maximum minus rated (over the whole run, as
    the guarantee judges it)."""
    rated = 1.0 if s.get("formulation") == "per-unit" else 0.0
    x, h = s.get("speed_max"), s.get("head_max")
    return (None if x is None else x - rated), (None if h is None else h - rated)


def waterway_table(summaries: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Rigid against elastic waterway per case, for every case run with both: speed and head
    rise [% of rated], their differences [percentage points], which differences reach the
    guarantee's resolution (whole percent by default: ``difference_exceeds_resolution``), and
    which rises differ once rounded to it (``rounded_rises_differ``: the verdict's own view).
    Empty unless both waterways were run.

    A case is the same in both if its case id and formulation agree and its parameter set is
    the same up to the suffix ``-elastic`` (``fit5`` and ``fit5-elastic``)."""
    pairs: dict[tuple[str, str, str], dict[str, dict[str, Any]]] = {}
    for s in summaries:
        if s.get("bad_input") or s.get("case") is None or s.get("parameter_set") is None:
            continue
        base = str(s["parameter_set"]).removesuffix(ELASTIC_SUFFIX)
        key = (str(s["case"]), str(s.get("formulation")), base)
        pairs.setdefault(key, {})[s.get("waterway") or "rigid"] = s
    rows = []
    for (case, _, base), by_way in pairs.items():
        if "rigid" not in by_way or "elastic" not in by_way:
            continue
        r, e = by_way["rigid"], by_way["elastic"]
        (xr, hr), (xe, he) = _rises(r), _rises(e)
        res = r.get("guarantee_resolution") or 0.01
        exceeds, rounded = [], []
        for name, a, b in (("speed", xr, xe), ("head", hr, he)):
            if a is None or b is None:
                continue
            if abs(b - a) >= res:
                exceeds.append(name)
            # rounded as the verdict rounds: half up, in decimal (metrics.round_half_up)
            if round_half_up(a, res) != round_half_up(b, res):
                rounded.append(name)
        rows.append(
            {
                "case": case,
                "set": base,
                "speed_rise_rigid_%": None if xr is None else 100.0 * xr,
                "speed_rise_elastic_%": None if xe is None else 100.0 * xe,
                "d_speed_pp": None if xr is None or xe is None else 100.0 * (xe - xr),
                "head_rise_rigid_%": None if hr is None else 100.0 * hr,
                "head_rise_elastic_%": None if he is None else 100.0 * he,
                "d_head_pp": None if hr is None or he is None else 100.0 * (he - hr),
                "resolution_%": 100.0 * res,
                "difference_exceeds_resolution": ", ".join(exceeds) or "no",
                "rounded_rises_differ": ", ".join(rounded) or "no",
                "verdict_rigid": _verdict(r.get("guarantee_pass")),
                "verdict_elastic": _verdict(e.get("guarantee_pass")),
                "complete": bool(r.get("complete")) and bool(e.get("complete")),
            }
        )
    return pd.DataFrame(rows)


def format_table(frame: pd.DataFrame) -> str:
    """Fixed-width text of a suite table (blank for missing values)."""
    if frame.empty:
        return "(none)"

    def fmt(v: Any) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return ""
        if isinstance(v, float):
            return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.3e}"
        return str(v)

    return frame.astype(object).map(fmt).to_string(index=False)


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
