"""Scenario overrides from the API's keywords (:func:`dotted_overrides`, for every function of
:mod:`hydrocosim.api`) and from the command line's options (:func:`command_line_overrides`,
for every verb that runs a scenario: ``hydrocosim run``, ``suite``, ``steps``, ``export``,
``rotor`` and the study verbs of :mod:`hydrocosim.studies.commands`): each override remembers
where it came from, so that a bad value is blamed on the keyword or the option, not on the
scenario file."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import ScenarioError

if TYPE_CHECKING:
    from .unit.scenario import Overrides


SHORT_OVERRIDES: dict[str, str] = {
    "step": "coupling.step",
    "rtol": "coupling.rtol",
    "atol": "coupling.atol",
    "min_step": "coupling.min_step",
    "max_step": "coupling.max_step",
    "scheme": "coupling.scheme",
    "extrapolation": "coupling.extrapolation",
    "order": "coupling.order",
    "end_time": "scenario.end_time",
    "parameter_set": "scenario.parameter_set",
    "stop_at_standstill": "scenario.stop_at_standstill",
    "fmus": "fmus.kind",
    "fmi": "fmus.fmi",
    "waterway": "fmus.waterway",
}
"""Keyword arguments that set a scenario field other than a parameter."""
FMU_PARAMETERS = ("substep", "start_on_rated_orbit", "surge_tank", "moc_step")
"""FMU parameters that are not model parameters of the catalogue."""


def dotted_overrides(
    keywords: Mapping[str, Any],
    overrides: Mapping[str, Any] | None = None,
    parameters: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Dotted scenario overrides from keyword arguments (see the module docstring), an
    explicit mapping of dotted names and a mapping of model or FMU parameters, each remembering
    where it came from (a bad value is blamed on ``keyword argument: T_w`` or ``parameters:
    T_w``, not on the scenario file); :class:`ScenarioError` for an unknown keyword or
    parameter, or a parameter given twice."""
    from hydrocosim.fmus.physics.parameters import catalogue, is_parameter_set_file

    from .unit.scenario import Overrides

    out = Overrides(overrides)
    for key in overrides or {}:
        out.origins.setdefault(key, ("overrides", key))
    names = catalogue()
    for key, value in keywords.items():
        if key == "parameter_set" and is_parameter_set_file(str(value)):
            # a set file relative to the current folder, as --parameter-set
            out.set(SHORT_OVERRIDES[key], str(Path(value).absolute()), "keyword argument", key)
        elif key in SHORT_OVERRIDES:
            out.set(SHORT_OVERRIDES[key], value, "keyword argument", key)
        elif key in names or key in FMU_PARAMETERS:
            out.set(f"parameters.{key}", value, "keyword argument", key)
        else:
            from .unit.hints import did_you_mean

            hint = did_you_mean(key, [*SHORT_OVERRIDES, *names, *FMU_PARAMETERS])
            raise ScenarioError(
                "keyword argument",
                key,
                f"expected one of {', '.join(SHORT_OVERRIDES)}, a model parameter "
                f"({', '.join(list(names)[:4])}, ...) or {', '.join(FMU_PARAMETERS)}; "
                "other fields through overrides={'section.field': value}" + hint,
            )
    for key, value in (parameters or {}).items():
        if key not in names and key not in FMU_PARAMETERS:
            from .unit.hints import did_you_mean

            fields = "; scenario fields are keyword arguments" if key in SHORT_OVERRIDES else ""
            raise ScenarioError(
                "parameters",
                key,
                f"expected a model parameter ({', '.join(list(names)[:4])}, ...) or one of "
                f"{', '.join(FMU_PARAMETERS)}{fields}"
                + did_you_mean(key, [*names, *FMU_PARAMETERS]),
            )
        if key in keywords:
            raise ScenarioError("parameters", key, "given twice: also as a keyword argument")
        out.set(f"parameters.{key}", value, "parameters", key)
    return out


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
