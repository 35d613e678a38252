"""Command line ``hydrocosim`` (argparse): ``run``, ``suite``, ``build``, ``turbine fit`` and the
study verbs (``sweep``, ``optimize``, ``calibrate``: :mod:`hydrocosim.studies.commands`).

Exit status: 0 success, 1 a run stopped early (FMU failure, NaN/Inf, Ctrl-C, SIGTERM, SIGHUP),
2 bad input (scenario file, override, FMU file, connection, output path). Errors are one line
on stderr; ``--debug`` adds the traceback.
"""

from __future__ import annotations

import argparse
import math
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .errors import (
    EXIT_BAD_INPUT,
    EXIT_OK,
    EXIT_RUN_FAILURE,
    HydrocosimError,
    ScenarioError,
    one_line,
    printable,
)
from .fmus.version import __version__

PROG = "hydrocosim"


def _say(*parts: object, file: Any = None, sep: str = " ") -> None:
    """``print`` with every character a terminal would act on escaped (:func:`printable`):
    text from scenario files and FMUs reaches the terminal as text."""
    print(printable(sep.join(str(p) for p in parts)), file=file or sys.stdout)


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    """Dotted scenario overrides from ``--step``, ``--rtol``, ``--atol``, ``--min-step``,
    ``--max-step``, ``--error``, ``--scheme``, ``--end``, ``--extrapolation``, ``--fmus``,
    ``--fmi``, ``--waterway``, ``--parameter-set`` and ``--set NAME=VALUE``, each remembering
    its option
    (a bad value is then blamed on the command line, not on the scenario file)."""
    from .unit.scenario import Overrides, parse_value

    out = Overrides()
    for option, dest, key in (
        ("--step", "step", "coupling.step"),
        ("--rtol", "rtol", "coupling.rtol"),
        ("--atol", "atol", "coupling.atol"),
        ("--min-step", "min_step", "coupling.min_step"),
        ("--max-step", "max_step", "coupling.max_step"),
        ("--error", "error", "coupling.error"),
        ("--scheme", "scheme", "coupling.scheme"),
        ("--extrapolation", "extrapolation", "coupling.extrapolation"),
        ("--end", "end", "scenario.end_time"),
        ("--fmus", "fmus", "fmus.kind"),
        ("--fmi", "fmi", "fmus.fmi"),
        ("--waterway", "waterway", "fmus.waterway"),
    ):
        if getattr(args, dest, None) is not None:
            out.set(key, getattr(args, dest), "command line", option)
    parameter_set = getattr(args, "parameter_set", None)
    if parameter_set is not None:
        out.set(
            "scenario.parameter_set", _set_name(parameter_set), "command line", "--parameter-set"
        )
    for item in args.set or []:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise ScenarioError("command line", "--set", f"expected NAME=VALUE, got {item!r}")
        try:
            value = parse_value(text)
        except ValueError:
            raise ScenarioError(
                "command line",
                f"--set {name.strip()}",
                f"expected a number or true/false, got {text!r}",
            ) from None
        out.set(f"parameters.{name.strip()}", value, "command line", f"--set {name.strip()}")
    return out


def _set_name(text: str) -> str:
    """A ``--parameter-set``: a bundled set's name, or a file made absolute (relative to the
    current folder)."""
    from hydrocosim.fmus.physics.parameters import is_parameter_set_file

    return str(Path(text).absolute()) if is_parameter_set_file(text) else text


def format_summary(s: dict[str, Any]) -> str:
    """Human-readable lines of a run summary (:func:`hydrocosim.unit.describe.format_summary`;
    a plant's: each unit's lines and the Waterway's)."""
    if s.get("units"):
        from .unit.plant_summary import format_plant_summary

        return format_plant_summary(s, format_summary)
    from .unit.describe import format_summary as describe

    return describe(s)


def _phase_printer(bars: bool) -> Any:
    """A listener of :mod:`hydrocosim.phases`: a line on stderr when a long phase starts,
    a progress bar while it reports progress (unless ``bars`` is False), its time at the end."""
    from .phases import PhaseEvent

    open_bars: dict[str, Any] = {}

    def listen(event: PhaseEvent) -> None:
        if event.state == "start":
            _say(f"{PROG}: {event.detail or event.name} ...", file=sys.stderr)
        elif event.state == "progress" and bars and event.fraction is not None:
            bar = open_bars.get(event.name)
            if bar is None:
                from tqdm import tqdm

                bar = open_bars[event.name] = tqdm(
                    total=100, unit="%", file=sys.stderr, leave=False, desc=event.name
                )
            bar.update(round(100 * event.fraction) - bar.n)
        elif event.state == "end":
            bar = open_bars.pop(event.name, None)
            if bar is not None:
                bar.close()
            if not event.ok:
                return
            _say(
                f"{PROG}: {event.detail or event.name}: done in {event.elapsed or 0.0:.1f} s",
                file=sys.stderr,
            )

    return listen


def _progress_bar(disable: bool):
    from tqdm import tqdm

    bar = None

    def update(k: int, n: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=n, unit="step", file=sys.stderr, disable=disable, leave=False)
        bar.update(k - bar.n)

    def close() -> None:
        nonlocal bar
        if bar is not None:
            bar.close()
            bar = None

    return update, close


def _phases(quiet: bool, before: Any = None, only: tuple[str, ...] = ()) -> Any:
    """Show each long phase (:mod:`hydrocosim.phases`; those named in ``only`` if given) on
    stderr as :func:`_phase_printer` does, ``before(name)`` first as a phase starts (e.g. to
    close a finished progress bar); silent with ``quiet`` (``--no-progress``)."""
    from .phases import PhaseEvent, listening

    printer = _phase_printer(bars=True)

    def show(event: PhaseEvent) -> None:
        if only and event.name not in only:
            return
        if before is not None and event.state == "start":
            before(event.name)
        printer(event)

    return listening(None if quiet else show)


def cmd_run(args: argparse.Namespace) -> int:
    """``hydrocosim run SCENARIO``."""
    from . import api
    from .results import check_output_file, write_json

    update, close = _progress_bar(args.no_progress)
    out_dir = Path(args.out) if args.out else None
    scenario_path = Path(args.scenario)
    with _phases(args.no_progress, before=lambda phase: close()):
        try:
            if scenario_path.suffix.lower() == ".ssp":  # an SSP package (interop/ssp.py)
                from .interop.run import default_ssp_out_dir, run_ssp

                if args.monolithic:
                    raise ScenarioError(args.scenario, "--monolithic", "expected a scenario file")
                if out_dir is None:
                    out_dir = default_ssp_out_dir(scenario_path)
                if args.json:  # checked before anything runs
                    check_output_file(
                        Path(args.json), "--json", inputs=[scenario_path], folders=[out_dir]
                    )
                out = run_ssp(
                    scenario_path,
                    out_dir,
                    progress=update,
                    plots=not args.no_plots,
                    overrides=_overrides(args),
                    force=args.force,
                )
            else:
                from .unit.result_paths import default_out_dir
                from .unit.scenario import load_scenario

                overrides = _overrides(args)
                if out_dir is None:  # the rule of hydrocosim suite (unit/runner.py)
                    scenario = load_scenario(scenario_path, overrides)
                    out_dir = default_out_dir(scenario, scenario_path, monolithic=args.monolithic)
                if args.json:  # checked before anything runs
                    check_output_file(
                        Path(args.json), "--json", inputs=[scenario_path], folders=[out_dir]
                    )
                out = api.run(
                    scenario_path,
                    out=out_dir,
                    progress=update,
                    plots=not args.no_plots,
                    monolithic=args.monolithic,
                    overrides=overrides,
                    force=args.force,
                )
        finally:
            close()
    cause = out.result.error.__cause__ if out.result.error is not None else None
    if getattr(args, "debug", False) and cause is not None:
        traceback.print_exception(cause, file=sys.stderr)
    _say(f"results written to {out.out_dir}" + _report_note(out.files))
    if out.previous is not None:
        _say(f"the results this incomplete run replaced are kept in {out.previous}")
    if out.scenario is not None:
        _say(format_summary(out.summary))
    elif not out.result.complete:  # a package of another tool: no metrics, but why it stopped
        frame = out.result.frame
        last = f"{frame['time'].iloc[-1]:.6g}" if len(frame) else "none"
        _say(f"INCOMPLETE, results up to t = {last} s (the last good point): {out.error}")
    if args.json:
        write_json(Path(args.json), [out.record])
        _say(f"JSON record written to {args.json}")
    return EXIT_OK if out.result.complete else EXIT_RUN_FAILURE


def cmd_suite(args: argparse.Namespace) -> int:
    """``hydrocosim suite [FOLDER ...]``."""
    from tqdm import tqdm

    from . import api, phases
    from .results import write_json
    from .unit import suite as suite_module

    paths, root = suite_module.collect(args.folder or ["scenarios"])
    out_root = Path(args.out) if args.out else Path("results")
    if args.json:  # checked before anything runs
        from .results import check_output_file

        check_output_file(
            Path(args.json),
            "--json",
            inputs=paths,
            folders=[
                *suite_module.case_out_dirs(paths, out_root, root),
                out_root / suite_module.TABLES_FOLDER,
            ],
        )
    bar = tqdm(total=len(paths), unit="case", file=sys.stderr, disable=args.no_progress)
    # a case's own phases would be a line per case: the bar counts the cases
    with _phases(args.no_progress, before=lambda phase: bar.clear(), only=(phases.BUILD_FMUS,)):
        try:
            result = api.suite(
                paths,
                root=root,
                out=out_root,
                jobs=args.jobs,
                plots=not args.no_plots,
                on_done=lambda s: bar.update(1),
                overrides=_overrides(args),
                force=args.force,
            )
        finally:
            bar.close()
    summaries = result.summaries
    _say(
        "Closure laws (maxima over the whole run; verdict NB/T 10342-2019: speed rise <= 45 %,"
        " head rise <= 30 %, rises rounded half up to whole percent):"
    )
    _say(suite_module.format_table(result.closure))
    _say("\nSteady operation and load steps (rotor amplitudes in mm):")
    _say(suite_module.format_table(result.load))
    windows = result.rejections
    if not windows.empty:
        _say("\nLoad rejections (rotor amplitude in mm per window, cf. Fig. 3):")
        _say(suite_module.format_table(windows))
        for s in summaries:
            for w in s.get("validity_warnings") or []:
                _say(f"  {s['case']}: {w}")
    waterways = result.waterways
    if not waterways.empty:
        _say(
            "\nRigid against elastic waterway (rises in % of rated, over the whole run; "
            "differences in percentage points):"
        )
        _say(suite_module.format_table(waterways))
    plants = result.plants
    if not plants.empty:
        _say("\nPlants (a row per unit; rises in % of rated; surges of the tank in m):")
        _say(suite_module.format_table(plants))
    for s in summaries:
        if s.get("error"):
            _say("\n" + _error_line(s))
    _say(
        f"\nsuite tables and figures written to {out_root / suite_module.TABLES_FOLDER}"
        + _report_note(result.files)
    )
    if args.json:
        write_json(Path(args.json), result.records)
        _say(f"JSON records written to {args.json}")
    return result.exit_code


def _report_note(files: dict[str, Path]) -> str:
    """``; open report.html`` naming the report, if one was written."""
    report = files.get("report") or files.get("report.html")
    return f"; open {report}" if report else ""


def cmd_report(args: argparse.Namespace) -> int:
    """``hydrocosim report DIR``: rebuild ``report.html`` of a run or suite result folder."""
    from .unit.report import write_report

    for folder in args.folder:
        _say(f"report written to {write_report(Path(folder))}")
    return EXIT_OK


def _error_line(summary: dict[str, Any]) -> str:
    """``<scenario>: <error>``, naming the scenario once (a bad-input message starts with its
    file already)."""
    name, error = summary.get("scenario"), str(summary["error"])
    first = error.split(": ", 1)[0]
    if not name or first.endswith(str(name)) or Path(first).name == Path(str(name)).name:
        return error
    return f"{name}: {error}"


def cmd_steps(args: argparse.Namespace) -> int:
    """``hydrocosim steps SCENARIO``: the coupling step-size study."""
    from . import api
    from .results import write_json
    from .unit import steps as steps_module

    schemes = [s.strip() for s in args.schemes.split(",") if s.strip()]
    out = Path(args.out) if args.out else Path("results") / "steps" / Path(args.scenario).stem
    overrides = _overrides(args)
    if args.json:  # checked before anything runs
        from .results import check_output_file

        check_output_file(Path(args.json), "--json", inputs=[Path(args.scenario)], folders=[out])
    try:
        rtols = (
            []
            if args.rtols.strip().lower() == "none"
            else [float(x) for x in args.rtols.split(",") if x.strip()]
        )
        if any(not (r > 0.0 and math.isfinite(r)) for r in rtols):
            raise ValueError
    except ValueError:
        raise ScenarioError(
            "command line",
            "--rtols",
            f"expected tolerances such as 1e-2,1e-3 or none, got {args.rtols!r}",
        ) from None
    with _phases(args.no_progress):
        study = api.steps(
            Path(args.scenario),
            args.steps,
            schemes=schemes,
            out=out,
            plots=not args.no_plots,
            progress=not args.no_progress,
            overrides=overrides,
        )
    _say(steps_module.format_table(study.rows, study.orders))
    _say(f"monolithic reference (DOP853, rtol 1e-10): {study.reference_wall_s:.2f} s")
    files = [n for n in study.files if n.endswith(".png")]
    _say(f"table written to {out / 'steps.csv'}" + (f", plots {', '.join(files)}" if files else ""))
    if args.json:
        frame = study.frame
        keys = (
            "scheme",
            "step",
            "rtol",
            "steps",
            "rejected",
            "speed_error_max",
            "head_error_max",
            "displacement_error_max",
            "wall_s",
        )
        records = {
            "scenario": str(args.scenario),
            "reference_wall_s": study.reference_wall_s,
            "rows": [
                {k: _json_number(r[k]) for k in (*keys, *r.keys()) if k in r}
                for r in frame.to_dict("records")
            ],
            "order": study.orders,
        }
        write_json(Path(args.json), records)
        _say(f"JSON written to {args.json}")
    return EXIT_OK if all(r.complete for r in study.rows) else EXIT_RUN_FAILURE


def _json_number(value: Any) -> Any:
    """NaN (a fixed row's tolerance, an adaptive row's step) as JSON null."""
    return None if isinstance(value, float) and math.isnan(value) else value


def cmd_build(args: argparse.Namespace) -> int:
    """``hydrocosim build [--out DIR] [--fmi 3] [--native]``."""
    from . import api

    paths = api.build(args.out, kind="native" if args.native else "pythonfmu", fmi=args.fmi)
    folder = Path(next(iter(paths.values()))).parent
    _say(folder)
    return EXIT_OK


def cmd_export(args: argparse.Namespace) -> int:
    """``hydrocosim export SCENARIO -o system.ssp``."""
    from . import api

    out = api.export(Path(args.scenario), Path(args.output), overrides=_overrides(args))
    _say(f"SSP package written to {out}")
    return EXIT_OK


def cmd_rotor(args: argparse.Namespace) -> int:
    """``hydrocosim rotor``: Campbell diagram, critical speeds, stability, unbalance response."""
    from hydrocosim.fmus.physics.parameters import ParameterError, parameter_set_label

    from .results import write_json
    from .unit.rotor import format_rotor_summary, parse_speeds, rotor_analysis

    try:
        speeds = parse_speeds(args.speeds)
    except ValueError as exc:
        raise ScenarioError("command line", "--speeds", str(exc)) from None
    overrides: dict[str, float] = {}
    for item in args.set or []:
        name, sep, text = item.partition("=")
        try:
            if not sep or not name.strip():
                raise ValueError
            overrides[name.strip()] = float(text)
        except ValueError:
            raise ScenarioError(
                "command line", "--set", f"expected NAME=NUMBER, got {item!r}"
            ) from None
    try:
        analysis = rotor_analysis(
            _set_name(args.parameter_set), overrides, speeds, args.hydraulics, args.runaway
        )
    except ParameterError as exc:
        field = "--parameter-set" if "parameter set" in str(exc) else "--set"
        raise ScenarioError("command line", field, str(exc)) from None
    except (ValueError, ArithmeticError) as exc:  # e.g. an overdamped or singular shaft
        # the parameters are to blame only if the shaft cannot be analysed up to rated speed
        field = "--set"
        try:
            rated = [0.0, 1.0]
            rotor_analysis(_set_name(args.parameter_set), overrides, rated, args.hydraulics, 1.0)
            field = "--speeds"
        except (ValueError, ArithmeticError, ParameterError):
            pass
        hint = (
            "; expected speeds at which it is underdamped (it is from standstill to rated)"
            if field == "--speeds"
            else ""
        )
        raise ScenarioError("command line", field, f"shaft not analysable: {exc}{hint}") from None
    label = parameter_set_label(args.parameter_set)
    out = Path(args.out) if args.out else Path("results") / "rotor" / label
    files = analysis.save(out, plots=not args.no_plots)
    print(format_rotor_summary(analysis))
    print(f"rotor table, critical speeds and plots written to {out} ({len(files)} files)")
    if args.json:
        write_json(Path(args.json), analysis.summary())
        print(f"JSON written to {args.json}")
    return EXIT_OK


def _add_rotor_parser(sub: Any, debug: argparse.ArgumentParser) -> None:
    """The ``rotor`` subcommand (:func:`cmd_rotor`)."""
    p = sub.add_parser(
        "rotor",
        parents=[debug],
        help="rotordynamics of the shaft: Campbell diagram, critical speeds, stability",
    )
    p.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="override one parameter (repeatable)"
    )
    p.add_argument(
        "--parameter-set",
        default="table1",
        metavar="NAME",
        help="a bundled set or a parameter set file (FILE.toml); default table1",
    )
    p.add_argument(
        "--speeds",
        default="0:3:151",
        metavar="START:STOP:N",
        help="rotation speeds, fraction of rated (default 0:3:151, up to beyond runaway)",
    )
    p.add_argument(
        "--hydraulics",
        choices=["rated", "affinity"],
        default="rated",
        help="flow and head against speed: held at rated (default) or Q = X, H = X^2",
    )
    p.add_argument(
        "--runaway",
        type=float,
        metavar="X",
        help="runaway speed to mark [pu] (default: zero-torque line at full opening)",
    )
    p.add_argument("--out", metavar="DIR", help="output folder (default results/rotor/<set>)")
    p.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.set_defaults(func=cmd_rotor)


def step_value(text: str) -> float | str:
    """``--step``: a step in seconds, or ``adaptive``."""
    if text.strip().lower() == "adaptive":
        return "adaptive"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a step in seconds or 'adaptive', got {text!r}"
        ) from None


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--step",
        type=step_value,
        metavar="S|adaptive",
        help="coupling step [s], or 'adaptive': chosen by the master within --rtol/--atol "
        "(coupling.step)",
    )
    p.add_argument("--rtol", type=float, help="relative tolerance of adaptive steps")
    p.add_argument("--atol", type=float, help="absolute tolerance of adaptive steps")
    p.add_argument("--min-step", type=float, metavar="S", help="smallest adaptive step [s]")
    p.add_argument("--max-step", type=float, metavar="S", help="largest adaptive step [s]")
    p.add_argument(
        "--error",
        choices=["inputs", "doubling"],
        help="error estimate of adaptive steps (default: doubling for a closure law, else inputs)",
    )
    p.add_argument("--scheme", choices=["jacobi", "gauss-seidel"], help="coupling scheme")
    p.add_argument(
        "--extrapolation",
        choices=["none", "linear"],
        help="inputs over a coupling step: held (none) or extrapolated (linear) "
        "(coupling.extrapolation)",
    )
    p.add_argument("--end", type=float, help="end time [s] (scenario.end_time)")
    _add_parameter_options(p)
    _add_fmu_options(p)
    p.add_argument("--json", metavar="FILE", help="write the machine-readable records (a list)")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument(
        "--no-progress", action="store_true", help="no progress bar, no lines for the long phases"
    )


def _add_parameter_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--parameter-set",
        metavar="NAME",
        help="a bundled parameter set or a parameter set file, FILE.toml (scenario.parameter_set)",
    )
    p.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="override one parameter (repeatable)"
    )


def _add_fmu_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--fmus",
        choices=["pythonfmu", "native"],
        help="kind of the built FMUs the blocks run (fmus.kind; default pythonfmu)",
    )
    p.add_argument(
        "--fmi",
        type=int,
        choices=[2, 3],
        help="FMI version of the built FMUs the blocks run (fmus.fmi; default 2)",
    )
    p.add_argument(
        "--waterway",
        choices=["rigid", "elastic"],
        help="penstock model: rigid water column or elastic (fmus.waterway; default rigid)",
    )


# -- design studies (hydrocosim.studies): one parser function per verb --------------------------
def _study_command(name: str) -> Any:
    """The study verb ``name`` of :mod:`hydrocosim.studies.commands`, imported when it runs (it
    loads Dask, pymoo and scipy: ``hydrocosim --help`` does not)."""

    def command(args: argparse.Namespace) -> int:
        from .studies import commands

        return int(getattr(commands, name)(args))

    command.__name__ = name
    return command


def _add_study_options(p: argparse.ArgumentParser) -> None:
    """Options every study verb shares: where the runs go, where the results go."""
    p.add_argument(
        "--jobs",
        type=int,
        metavar="N",
        help="worker processes of the local cluster, N >= 1 (default and most: one per CPU, "
        "per run and per 256 MiB of available memory)",
    )
    p.add_argument(
        "--scheduler", metavar="ADDR", help="run on an existing Dask cluster (tcp://HOST:PORT)"
    )
    p.add_argument(
        "--timeout", type=float, default=10.0, metavar="S", help="seconds to reach --scheduler"
    )
    p.add_argument(
        "--worker-timeout",
        type=float,
        default=60.0,
        metavar="S",
        help="seconds with no worker (or the scheduler unreachable) before the study stops "
        "(default 60)",
    )
    p.add_argument("--out", metavar="DIR", help="study folder (default results/studies/...)")
    p.add_argument(
        "--resume", action="store_true", help="continue the study in --out: run what is missing"
    )
    p.add_argument(
        "--metric", action="append", metavar="KEY", help="also keep this summary key (repeatable)"
    )
    _add_run_options(p)


def add_sweep_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """``hydrocosim sweep SCENARIO --vary NAME=START:STOP:N ... [--sample lhs:N]``."""
    p = sub.add_parser("sweep", parents=parents, help="parameter sweep: a grid or an LHS sample")
    p.add_argument("scenario", help="base scenario file (TOML)")
    p.add_argument(
        "--vary",
        action="append",
        metavar="NAME=START:STOP:N",
        help="an input and its values (START:STOP:N, V1,V2,..., or START:STOP with --sample): "
        "a catalogue parameter, step, law.K.time, law.K.opening, load.change (repeatable)",
    )
    p.add_argument("--sample", metavar="lhs:N", help="N Latin hypercube points instead of a grid")
    p.add_argument("--seed", type=int, help="seed of the sample")
    _add_study_options(p)
    p.set_defaults(func=_study_command("cmd_sweep"))


def add_optimize_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """``hydrocosim optimize SCENARIO --law two-stage|three-stage --objectives ...``."""
    p = sub.add_parser(
        "optimize", parents=parents, help="NSGA-II search of a closure law (Pareto set)"
    )
    p.add_argument("scenario", help="base closure-law scenario file (TOML)")
    p.add_argument("--law", choices=["two-stage", "three-stage"], default="two-stage")
    p.add_argument(
        "--objectives",
        metavar="KEY,KEY",
        help="summary keys minimised, -KEY maximised (default speed_rise,head_rise,"
        "rotor_amplitude_max)",
    )
    p.add_argument(
        "--constraint",
        action="append",
        metavar="KEY<=V",
        help="KEY<=VALUE or KEY>=VALUE (repeatable; default the scenario's [guarantee]; "
        "'none' for none)",
    )
    p.add_argument(
        "--bounds", action="append", metavar="NAME=LO:HI", help="bounds of d1, y1, d2, ..."
    )
    p.add_argument("--pop", type=int, default=24, help="population size (default 24)")
    p.add_argument("--gen", type=int, default=10, help="generations (default 10)")
    p.add_argument("--seed", type=int, default=1, help="seed (default 1)")
    p.add_argument("--paper", metavar="DIR", help="folder of the paper's law scenarios")
    _add_study_options(p)
    p.set_defaults(func=_study_command("cmd_optimize"))


def add_calibrate_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """``hydrocosim calibrate SCENARIOS --fit NAME ... --target KEY=VALUE ...``."""
    p = sub.add_parser(
        "calibrate", parents=parents, help="least squares of parameters to target metrics"
    )
    p.add_argument("scenarios", nargs="+", help="scenario files (TOML) or folders of them")
    p.add_argument(
        "--fit",
        action="append",
        metavar="NAME[=LO:HI]",
        help="a catalogue parameter to fit, with bounds (default the catalogue's range, else "
        "x/÷10) (repeatable)",
    )
    p.add_argument(
        "--target",
        action="append",
        metavar="KEY=VALUE",
        help="a summary key and its target: a number, or 'paper' for each scenario's [paper] "
        "value (repeatable)",
    )
    p.add_argument(
        "--max-evaluations", type=int, default=20, metavar="N", help="residual evaluations"
    )
    p.add_argument(
        "--sample",
        type=int,
        default=0,
        metavar="N",
        help="first evaluate N Latin hypercube points, start from the best (default 0)",
    )
    p.add_argument("--seed", type=int, default=1, help="seed of --sample (default 1)")
    _add_study_options(p)
    p.set_defaults(func=_study_command("cmd_calibrate"))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hydrocosim``."""
    from .turbine_cli import add_turbine_parser

    debug = argparse.ArgumentParser(add_help=False)
    debug.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks"
    )
    parser = argparse.ArgumentParser(
        prog=PROG,
        parents=[debug],
        description=(
            "Transient co-simulation of a hydropower unit: PenstockTurbine, GovernorServo and "
            "Shafting FMUs coupled by a master with fixed or error-controlled steps."
        ),
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", parents=[debug], help="run one scenario")
    p_run.add_argument("scenario", help="scenario file (TOML) or SSP package (.ssp)")
    p_run.add_argument(
        "--out", metavar="DIR", help="output folder (default results/<parameter_set>/<scenario>)"
    )
    p_run.add_argument(
        "--force",
        action="store_true",
        help="replace an output folder that holds another scenario's results; run beyond the "
        "cost and step-stability guards (docs/reliability.md)",
    )
    p_run.add_argument(
        "--monolithic",
        action="store_true",
        help="solve with the monolithic reference (scipy DOP853) instead",
    )
    _add_run_options(p_run)
    p_run.set_defaults(func=cmd_run)
    p_suite = sub.add_parser("suite", parents=[debug], help="run every scenario of a folder")
    p_suite.add_argument(
        "folder",
        nargs="*",
        help="folders (or files) searched recursively for *.toml (default scenarios/); "
        "several, e.g. scenarios/closure/fit5 scenarios/elastic/closure, for the rigid "
        "against elastic table",
    )
    p_suite.add_argument("--out", metavar="DIR", help="results root (default results/)")
    p_suite.add_argument(
        "--jobs", type=int, default=1, metavar="N", help="run N cases in parallel processes"
    )
    p_suite.add_argument(
        "--force",
        action="store_true",
        help="replace output folders that hold another scenario's results; run beyond the "
        "cost and step-stability guards",
    )
    _add_run_options(p_suite)
    p_suite.set_defaults(func=cmd_suite)
    p_steps = sub.add_parser(
        "steps", parents=[debug], help=("coupling step-size study against the monolithic reference")
    )
    p_steps.add_argument("scenario", help="scenario file (TOML)")
    p_steps.add_argument(
        "--steps",
        default="1,2,5,10,20,50ms",
        help="communication steps, e.g. 1,2,5,10,20,50ms (default)",
    )
    p_steps.add_argument(
        "--schemes",
        default=",".join(
            ["jacobi", "gauss-seidel", "jacobi+extrapolation", "gauss-seidel+extrapolation"]
        ),
        help="comma-separated: jacobi, gauss-seidel, jacobi+extrapolation, "
        "gauss-seidel+extrapolation (default: all)",
    )
    p_steps.add_argument(
        "--rtols",
        default="1e-2,1e-3,1e-4",
        metavar="R,R",
        help="relative tolerances of the adaptive rows, for the schemes with extrapolation "
        "(default 1e-2,1e-3,1e-4; none for none)",
    )
    p_steps.add_argument("--end", type=float, help="end time [s] (scenario.end_time)")
    _add_parameter_options(p_steps)
    _add_fmu_options(p_steps)
    p_steps.add_argument("--out", metavar="DIR", help="output folder (default results/steps/…)")
    p_steps.add_argument("--json", metavar="FILE", help="write the rows and orders as JSON")
    p_steps.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p_steps.add_argument("--no-progress", action="store_true", help="no per-run lines")
    p_steps.set_defaults(func=cmd_steps, step=None, scheme=None, extrapolation=None)
    p_build = sub.add_parser(
        "build", parents=[debug], help="build the FMUs (three blocks, ElasticPenstockTurbine)"
    )
    p_build.add_argument("--out", metavar="DIR", help="output folder (default: the FMU cache)")
    p_build.add_argument(
        "--fmi",
        type=int,
        choices=[2, 3],
        default=2,
        help="FMI version: 2 (default) or 3 (pythonfmu3, or the native FMI 3.0 glue)",
    )
    p_build.add_argument(
        "--native",
        action="store_true",
        help="build the native (C) FMUs, which run in any FMI host (needs a C compiler)",
    )
    p_build.set_defaults(func=cmd_build)
    p_report = sub.add_parser(
        "report", parents=[debug], help="rebuild report.html of a run or suite result folder"
    )
    p_report.add_argument(
        "folder",
        nargs="+",
        help="a run's result folder (summary.json) or a suite's tables folder (suite.json)",
    )
    p_report.set_defaults(func=cmd_report)
    p_export = sub.add_parser(
        "export", parents=[debug], help="write a scenario's coupled system as an SSP 1.0 package"
    )
    p_export.add_argument("scenario", help="scenario file (TOML)")
    p_export.add_argument(
        "-o", "--output", required=True, metavar="FILE.ssp", help="the SSP package to write"
    )
    p_export.add_argument("--step", type=step_value, help="coupling step [s] (coupling.step)")
    p_export.add_argument("--end", type=float, help="end time [s] (scenario.end_time)")
    _add_parameter_options(p_export)
    _add_fmu_options(p_export)
    p_export.set_defaults(func=cmd_export, scheme=None, extrapolation=None)
    _add_rotor_parser(sub, debug)
    add_turbine_parser(sub, debug)
    add_sweep_parser(sub, [debug])
    add_optimize_parser(sub, [debug])
    add_calibrate_parser(sub, [debug])
    return parser


OPTIONS = {"out": "--out", "output": "-o"}
"""The command line's names of the API's output keywords, for messages."""


def _as_option(exc: HydrocosimError) -> HydrocosimError:
    """An output error of the API named as the command line names it (``--out``, ``-o``,
    ``--force``): the API's messages use its keyword names."""
    from .results import OutputError

    if isinstance(exc, OutputError) and exc.field in OPTIONS:
        expected = exc.expected.replace("force=True", "--force")
        return OutputError(exc.file, OPTIONS[exc.field], expected)
    return exc


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    debug = getattr(args, "debug", False)
    from .phases import listening
    from .signals import interrupts_raise

    try:
        # SIGTERM and SIGHUP end a command as Ctrl-C does: a run stops between two steps and
        # writes its partial results, anything else stops where it is and cleans up
        # the long phases as lines on stderr, with progress bars; --no-progress: silent
        quiet = getattr(args, "no_progress", False)
        with interrupts_raise(), listening(None if quiet else _phase_printer(bars=True)):
            return int(args.func(args))
    except HydrocosimError as exc:
        if debug:
            traceback.print_exc()
        _say(f"{PROG}: error: {_as_option(exc)}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        _say(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_RUN_FAILURE
    except Exception as exc:
        if debug:
            traceback.print_exc()
        from .errors import missing_extra

        extra = missing_extra(exc)
        if extra is not None:  # an optional package this command needs: bad input, exit 2
            _say(f"{PROG}: error: {extra}", file=sys.stderr)
            return EXIT_BAD_INPUT
        _say(
            f"{PROG}: internal error: {type(exc).__name__}: {one_line(str(exc))}"
            + ("" if debug else " (use --debug for the traceback)"),
            file=sys.stderr,
        )
        return EXIT_RUN_FAILURE


if __name__ == "__main__":
    sys.exit(main())
