"""The study verbs of the command line (``hydrocosim sweep``, ``optimize``, ``calibrate``):
argparse namespaces in, the study API called, lines printed, an exit status out. The parsers
are in :mod:`hydrocosim.cli`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..errors import EXIT_OK, EXIT_RUN_FAILURE, ScenarioError


def _echo(text: str) -> None:
    print(text, file=sys.stderr)


def _client(args: argparse.Namespace) -> Any:
    return args.scheduler or None


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    """Dotted overrides of the base scenario from ``--set``, ``--end``, ``--step``, ..."""
    from ..overrides import command_line_overrides

    return command_line_overrides(args)


def _records(frame: Any) -> list[dict[str, Any]]:
    """Rows as JSON-ready records (NaN → null)."""
    return frame.astype(object).where(frame.notna(), None).to_dict("records")


def _default_out(kind: str, scenario: str) -> Path:
    return Path("results") / "studies" / f"{kind}-{Path(scenario).stem}"


def _summary_line(frame: Any) -> str:
    counts = frame["status"].value_counts().to_dict()
    parts = [f"{n} {s}" for s, n in sorted(counts.items())]
    return f"{len(frame)} runs: " + ", ".join(parts)


def cmd_sweep(args: argparse.Namespace) -> int:
    """``hydrocosim sweep SCENARIO --vary NAME=START:STOP:N ...``."""
    from ..results import write_json
    from .inputs import parse_sample, parse_vary
    from .sweep import Sweep

    if not args.vary:
        raise ScenarioError("command line", "--vary", "expected at least one NAME=START:STOP:N")
    sample = parse_sample(args.sample) if args.sample else None
    ranges = [parse_vary(v, sampling=sample is not None) for v in args.vary]
    name = args.scenario
    study = Sweep(
        Path(name), ranges, args.metric, sample=sample, seed=args.seed, overrides=_overrides(args)
    )
    out = Path(args.out) if args.out else _default_out("sweep", name)
    _echo(
        f"sweep of {name}: {len(study.tasks)} runs over "
        + ", ".join(study.input_names)
        + (f" (Latin hypercube, seed {args.seed})" if sample else " (grid)")
        + f"; results in {out}"
    )
    frame = study.run(_client(args), out=out, **_run_options(args))
    print(_summary_line(frame))
    shown = [*study.input_names, "speed_max", "head_max", "rotor_amplitude_max", "status"]
    print(frame[[c for c in shown if c in frame]].to_string(index=False, max_rows=40))
    print(f"results written to {out} (results.parquet, results.csv, runs/, plots/)")
    if args.json:
        write_json(Path(args.json), _records(frame))
        print(f"JSON records written to {args.json}")
    failed = (frame["status"] != "complete").any()
    return EXIT_RUN_FAILURE if failed else EXIT_OK


def _run_options(args: argparse.Namespace) -> dict[str, Any]:
    """The keywords of a study's ``run`` that every study command takes the same way."""
    return {
        "resume": args.resume,
        "jobs": args.jobs,
        "progress": not args.no_progress,
        "plots": not args.no_plots,
        "timeout": args.timeout,
        "worker_timeout": args.worker_timeout,
        "debug": getattr(args, "debug", False),
        "echo": _echo,
    }


def _bounds(items: list[str] | None) -> dict[str, tuple[float, float]]:
    out = {}
    for item in items or []:
        name, sep, spec = item.partition("=")
        lo, sep2, hi = spec.partition(":")
        try:
            if not sep or not sep2:
                raise ValueError
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise ScenarioError(
                "command line", "--bounds", f"expected NAME=LO:HI, got {item!r}"
            ) from None
    return out


def cmd_optimize(args: argparse.Namespace) -> int:
    """``hydrocosim optimize SCENARIO --law two-stage ...``."""
    import pandas as pd

    from .optimize import Optimize

    objectives = [o for o in (args.objectives or "").split(",") if o.strip()] or None
    constraints = args.constraint
    if constraints and [c.strip().lower() for c in constraints] == ["none"]:
        constraints = []
    study = Optimize(
        Path(args.scenario),
        args.law,
        objectives,
        constraints,
        pop=args.pop,
        gen=args.gen,
        seed=args.seed,
        bounds=_bounds(args.bounds),
        metrics=args.metric,
        overrides=_overrides(args),
        paper=args.paper,
    )
    out = Path(args.out) if args.out else _default_out(f"optimize-{args.law}", args.scenario)
    pareto = study.run(_client(args), out=out, **_run_options(args))
    keys = [k for k, _ in study.objectives]
    law_cols = [c for c in pareto.columns if c.startswith("law.")]
    if pareto.empty:
        print("no feasible law found: the Pareto set is empty (more --pop/--gen, wider --bounds)")
    else:
        print(f"Pareto set: {len(pareto)} laws")
        with pd.option_context("display.width", 200):
            print(pareto[[*law_cols, *keys]].to_string(index=False, float_format="%.4f"))
    comparison = study.comparison
    if comparison is not None and len(comparison):
        print("\nThe paper's laws (rises printed in the paper / run here) and the Pareto set:")
        for _, r in comparison.iterrows():
            verdict = {True: "dominated or equalled", False: "not dominated", None: "n/a"}
            print(
                f"  {r['case']}: speed rise {100 * r['paper_speed_rise']:.1f} % / "
                f"{100 * r['speed_rise']:.2f} %, head rise {100 * r['paper_head_rise']:.1f} % / "
                f"{100 * r['head_rise']:.2f} %: {verdict[r['dominated_printed']]} / "
                f"{verdict[r['dominated_simulated']]}"
            )
    best = [n for n in study.files if n.startswith("best-")]
    print(f"results written to {out} (pareto.csv, pareto.png, {', '.join(best) or 'no best law'})")
    if args.json:
        from ..results import write_json

        write_json(Path(args.json), _records(pareto))
        print(f"JSON records (the Pareto set) written to {args.json}")
    return EXIT_OK if not pareto.empty else EXIT_RUN_FAILURE


def cmd_calibrate(args: argparse.Namespace) -> int:
    """``hydrocosim calibrate SCENARIOS --fit NAME ... --target KEY=VALUE ...``."""
    from .calibrate import Calibrate, parse_target

    paths: list[Path] = []
    for item in args.scenarios:
        p = Path(item)
        paths += sorted(p.glob("*.toml")) if p.is_dir() else [p]
    if not args.fit:
        raise ScenarioError("command line", "--fit", "expected at least one NAME")
    if not args.target:
        raise ScenarioError("command line", "--target", "expected at least one KEY=VALUE")
    targets = dict(parse_target(t) for t in args.target)
    study = Calibrate(
        paths,
        args.fit,
        targets,
        max_evaluations=args.max_evaluations,
        sample=args.sample,
        seed=args.seed,
        metrics=args.metric,
        overrides=_overrides(args),
    )
    out = Path(args.out) if args.out else _default_out("calibrate", paths[0].parent.name)
    _echo(
        f"calibration of {', '.join(study.names)} over {len(paths)} scenarios, "
        f"{len(study.table)} residuals; bounds "
        + ", ".join(
            f"{n} [{lo:g}, {hi:g}] ({src})"
            for n, (lo, hi), src in zip(study.names, study.bounds, study.bound_source, strict=True)
        )
    )
    table = study.run(_client(args), out=out, **_run_options(args))
    print(
        "best fit: "
        + ", ".join(f"{n} = {v:.6g} (start {p0:.6g})" for (n, v), p0 in zip(
            study.best.items(), study.start, strict=True))
        + f"; {study.result.message}"
    )  # fmt: skip
    shown = table.assign(
        residual_start=lambda f: (100 * f["residual_start"]).map("{:+.1f} %".format),
        residual_fitted=lambda f: (100 * f["residual_fitted"]).map("{:+.1f} %".format),
    )
    print(shown.to_string(index=False, float_format="%.4f"))
    rms0 = float((table["residual_start"] ** 2).mean() ** 0.5)
    rms1 = float((table["residual_fitted"] ** 2).mean() ** 0.5)
    print(f"rms residual {100 * rms0:.1f} % at the start, {100 * rms1:.1f} % fitted")
    print(f"results written to {out} (calibration.json, residuals.csv, residuals.png, runs/)")
    if args.json:
        from ..results import write_json

        write_json(Path(args.json), {"best": study.best, "residuals": _records(table)})
        print(f"JSON written to {args.json}")
    return EXIT_OK
