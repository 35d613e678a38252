"""``hydrocosim turbine fit``: the command line of :func:`hydrocosim.api.turbine_fit` (the
surface-cluster method on a runner characteristic, docs/turbine.md)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .errors import EXIT_OK, ScenarioError, printable


def _say(text: str) -> None:
    print(printable(text))


FIT_OPTIONS = {
    "output": "-o",
    "report": "--report",
    "regions": "--regions",
    "base": "--base",
    "rated": "--rated",
}
"""The keywords of :func:`hydrocosim.api.turbine_fit` as options of ``turbine fit``."""


def cmd_turbine_fit(args: argparse.Namespace) -> int:
    """``hydrocosim turbine fit CHARACTERISTIC.csv -o RUNNER.toml``."""
    from . import api

    try:
        out = api.turbine_fit(
            args.characteristic,
            args.output,
            regions=args.regions,
            rated=args.rated,
            base=args.base,
            description=args.description,
            report=args.report,
            plots=not args.no_plots,
        )
    except ScenarioError as exc:
        option = FIT_OPTIONS.get(exc.field)
        if option is None:
            raise
        where = "command line" if exc.file == "keyword argument" else exc.file
        raise type(exc)(where, option, exc.expected) from None
    fit = out.fit
    limits = ", ".join(f"{b:.6g}" for b in fit.runner.region_limits)
    how = "chosen" if fit.regions_chosen else "given"
    _say(
        f"surface cluster fitted to {args.characteristic} ({len(fit.table)} rows, region "
        f"limits {limits} {how}): rms residual torque {fit.torque_rms:.3g}, flow "
        f"{fit.flow_rms:.3g} pu"
    )
    for name, value in fit.runner.as_dict().items():
        _say(f"  {name} = {value:.10g}")
    _say(f"parameter set written to {out.parameter_set}")
    if out.report:
        _say(f"fit report written to {Path(out.report['report']).parent}")
    return EXIT_OK


def add_turbine_parser(sub: Any, debug: argparse.ArgumentParser) -> None:
    """``hydrocosim turbine fit``: the surface-cluster method on a runner characteristic."""
    p = sub.add_parser("turbine", parents=[debug], help="the turbine model of your runner")
    verbs = p.add_subparsers(dest="turbine_command", required=True)
    fit = verbs.add_parser(
        "fit",
        parents=[debug],
        help="fit the surface-cluster turbine (Eq. 2) to a characteristic: a parameter set",
    )
    fit.add_argument(
        "characteristic",
        help="CSV: opening, speed, head, flow, torque (per unit of the rated point), or "
        "opening, n11, Q11, M11 with D, n_r, H_r in a TOML file beside it",
    )
    fit.add_argument(
        "-o", "--output", required=True, metavar="RUNNER.toml", help="the parameter set file"
    )
    fit.add_argument(
        "--regions",
        default="auto:3",
        metavar="Y1,Y2|auto:3",
        help="the opening region limits, or auto:3 to choose them (default)",
    )
    fit.add_argument("--report", metavar="DIR", help="report folder (default <output>-fit)")
    fit.add_argument(
        "--base", default="table1", metavar="SET", help="the bundled set the file overrides"
    )
    fit.add_argument("--rated", metavar="FILE.toml", help="D, n_r, H_r of a unit-quantity table")
    fit.add_argument("--description", metavar="TEXT", help="the parameter set's description")
    fit.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    fit.set_defaults(func=cmd_turbine_fit)
