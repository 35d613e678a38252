"""Scenario overrides from the command line's options, which every verb that runs a scenario
shares (``hydrocosim run``, ``suite``, ``steps``, ``export``, ``rotor`` and the study verbs of
:mod:`hydrocosim.studies.commands`): each override remembers its option, so that a bad value is
blamed on the command line, not on the scenario file."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import ScenarioError

if TYPE_CHECKING:
    from .unit.scenario import Overrides


def command_line_overrides(args: argparse.Namespace) -> Overrides:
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
            "scenario.parameter_set",
            parameter_set_name(parameter_set),
            "command line",
            "--parameter-set",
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


def parameter_set_name(text: str) -> str:
    """A ``--parameter-set``: a bundled set's name, or a file made absolute (relative to the
    current folder)."""
    from hydrocosim.fmus.physics.parameters import is_parameter_set_file

    return str(Path(text).absolute()) if is_parameter_set_file(text) else text
