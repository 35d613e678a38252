"""Model parameters as data: the catalogue in ``parameters.toml`` and its named sets.

Every parameter has a value (set ``table1``), a unit, the block (FMU) that owns it, a physical
range (``min``, ``max``, each bound inclusive unless ``min_exclusive``/``max_exclusive``), a
source (paper Table 1, paper Eq. 2, assumed, calibrated) and a description. Named sets
(``table1``, ``fit5``, ``table1-literal-d``) override a few values, a parameter set file
(``*.toml``, :func:`read_parameter_set_file`) those of a named set; a user may override any
single parameter on top. The FMU parameters that are not model parameters (``substep``,
``moc_step``) have ranges in ``[fmu_parameters]``. :func:`check_value` says whether a value
lies in its range; :func:`limits` gives the size limits (law points, load changes, MOC
reaches, characters of a number, substeps of a step) of ``[limits]``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

CATALOGUE_FILE = Path(__file__).with_name("parameters.toml")

BLOCKS = ("PenstockTurbine", "GovernorServo", "Shafting", "ElasticPenstockTurbine")
"""Owners of catalogue parameters: the three blocks, and the elastic waterway's own
parameters (geometry of penstock, tunnel and surge tank)."""

BLOCK_VARIANTS: dict[str, tuple[str, ...]] = {"PenstockTurbine": ("ElasticPenstockTurbine",)}
"""Catalogue blocks whose parameters an FMU in a block's place may take besides the block's
own: an ``ElasticPenstockTurbine`` FMU sits in the ``PenstockTurbine`` place and takes T_w
(block ``PenstockTurbine``) and the ``ElasticPenstockTurbine`` parameters."""


class ParameterError(ValueError):
    """An unknown parameter name or set, or a value of the wrong kind."""


@dataclass(frozen=True)
class Parameter:
    """One model parameter of the catalogue."""

    name: str
    """Name as used in FMUs, scenario files and ``--set NAME=VALUE``."""
    value: float
    """Default value (set ``table1``) in ``unit``."""
    unit: str
    """SI unit, ``"1"`` for dimensionless or per-unit."""
    block: str
    """Owning FMU: one of :data:`BLOCKS` (``ElasticPenstockTurbine``: only the elastic FMU)."""
    source: str
    """Where the value comes from: paper Table 1, paper text, assumed, calibrated."""
    description: str
    """What it is, with the paper's symbol and equation."""
    min: float | None = None
    """Lower bound of the physical range (``None``: unbounded)."""
    max: float | None = None
    """Upper bound of the physical range (``None``: unbounded)."""
    min_exclusive: bool = False
    """The lower bound itself is outside the range (a mass, a clearance: > 0)."""
    max_exclusive: bool = False
    """The upper bound itself is outside the range."""
    integer: bool = False
    """A count: only whole numbers are in the range (``N_p``)."""

    def range_text(self) -> str:
        """The range as ``(0, 100] s``."""
        lo = "(" if self.min_exclusive or self.min is None else "["
        hi = ")" if self.max_exclusive or self.max is None else "]"
        a = "-inf" if self.min is None else f"{self.min:g}"
        b = "inf" if self.max is None else f"{self.max:g}"
        unit = "" if self.unit in ("1", "") else f" {self.unit}"
        return f"{lo}{a}, {b}{hi}{unit}"

    def check(self, value: float) -> str | None:
        """None if ``value`` is in the range, else what was expected (one line)."""
        return _check_range(self, value)


def number_text(x: float) -> str:
    """``x`` as ``{:g}`` prints it where that reads back as ``x``, else with the digits that
    tell it from its neighbours (``0.0100000001``, not ``0.01``)."""
    short = f"{x:g}"
    try:
        return short if float(short) == x else repr(float(x))
    except (TypeError, ValueError):
        return str(x)


def _check_range(p: Parameter, value: float) -> str | None:
    try:
        x = float(value)
    except (TypeError, ValueError):
        return f"expected a number in {p.range_text()}, got {value!r}"
    if math.isnan(x):
        return f"NaN is not a number this field takes; expected a number in {p.range_text()}"
    if math.isinf(x):
        return f"{x} is not a number this field takes; expected a number in {p.range_text()}"
    low = p.min is not None and (x <= p.min if p.min_exclusive else x < p.min)
    high = p.max is not None and (x >= p.max if p.max_exclusive else x > p.max)
    if low or high:
        kind = "a whole number" if p.integer else "a number"
        return f"expected {kind} in {p.range_text()}, got {number_text(x)}"
    if p.integer and not x.is_integer():
        return f"expected a whole number in {p.range_text()}, got {number_text(x)}"
    return None


def _parameter(name: str, entry: Mapping, block: str = "") -> Parameter:
    def bound(key: str) -> float | None:
        return float(entry[key]) if key in entry else None

    return Parameter(
        name=name,
        value=float(entry["value"]),
        unit=entry["unit"],
        block=entry.get("block", block),
        source=entry.get("source", ""),
        description=entry["description"],
        min=bound("min"),
        max=bound("max"),
        min_exclusive=bool(entry.get("min_exclusive", False)),
        max_exclusive=bool(entry.get("max_exclusive", False)),
        integer=bool(entry.get("integer", False)),
    )


@dataclass(frozen=True)
class Limits:
    """The size limits of ``[limits]`` in ``parameters.toml``: the scenario reader, the
    pythonfmu FMUs and the native FMUs (``hc_limits.h`` is generated from them) refuse the
    same things."""

    law_points: int
    """Points of a closure law."""
    load_changes: int
    """Changes of a load schedule (the LoadSchedule FMU)."""
    moc_reaches: int
    """MOC reaches N_p of the elastic penstock (the catalogue's max of ``N_p``)."""
    token_chars: int
    """Characters (bytes of UTF-8) of one number in a closure-law or load-schedule string."""
    substeps: int
    """RK4 substeps of one communication step: ``ceil(step/substep)`` stays below it."""


@cache
def limits() -> Limits:
    """The size limits (:class:`Limits`)."""
    data = _catalogue_data()["limits"]
    out = Limits(**{k: int(v) for k, v in data.items()})
    n_p = catalogue()["N_p"].max
    if n_p != out.moc_reaches:
        raise ParameterError(f"parameters.toml: N_p max {n_p} is not limits.moc_reaches")
    return out


@cache
def _catalogue_data() -> dict:
    with CATALOGUE_FILE.open("rb") as fh:
        return tomllib.load(fh)


@cache
def catalogue() -> dict[str, Parameter]:
    """All parameters by name, in file order."""
    return {name: _parameter(name, e) for name, e in _catalogue_data()["parameters"].items()}


@cache
def fmu_parameters() -> dict[str, Parameter]:
    """The FMU parameters with a numeric range that are not model parameters (``substep``),
    by name (block ``""``: every block has them)."""
    data = _catalogue_data().get("fmu_parameters", {})
    return {name: _parameter(name, e) for name, e in data.items()}


def check_value(name: str, value: float) -> str | None:
    """None if ``value`` lies in the range of the catalogue or FMU parameter ``name`` (or if
    ``name`` has no range), else what was expected, e.g. ``expected a number in (0, 100] s,
    got 0``."""
    p = catalogue().get(name) or fmu_parameters().get(name)
    return None if p is None else p.check(value)


def parameter_set_names() -> list[str]:
    """Names of the bundled parameter sets."""
    return list(_catalogue_data()["sets"])


def is_parameter_set_file(set_name: str) -> bool:
    """Whether ``set_name`` names a parameter set file (``*.toml``) rather than a bundled set."""
    return str(set_name).lower().endswith(".toml")


def parameter_set_label(set_name: str) -> str:
    """A short name of the set for folders and tables: the bundled set's name, or the file's
    stem (``my-runner`` for ``runners/my-runner.toml``)."""
    return Path(set_name).stem if is_parameter_set_file(set_name) else str(set_name)


@dataclass(frozen=True)
class ParameterSetFile:
    """A parameter set file: NAME = value lines on top of a bundled set (docs/turbine.md).

    ``description`` (text) and ``base`` (a bundled set, default ``table1``) are optional; every
    other key is a catalogue parameter with a number in its range. ``hydrocosim turbine fit``
    writes such files.
    """

    path: Path
    """The file."""
    base: str
    """The bundled set the values override."""
    description: str
    """Free text."""
    values: dict[str, float]
    """The file's parameter values by name, in file order."""


def read_parameter_set_file(path: Path | str) -> ParameterSetFile:
    """Read and check a parameter set file; :class:`ParameterError` naming the file, the key
    and what was expected."""
    path = Path(path)
    where = f"parameter set file {path}"
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"{where}: file does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{where}: not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{where}: cannot read: {exc}") from None
    base = data.pop("base", "table1")
    description = data.pop("description", "")
    sets = _catalogue_data()["sets"]
    if not isinstance(base, str) or base not in sets:
        raise ParameterError(f"{where}: base: expected one of {', '.join(sets)}, got {base!r}")
    if not isinstance(description, str):
        raise ParameterError(f"{where}: description: expected text, got {description!r}")
    cat, values = catalogue(), {}
    for name, value in data.items():
        if name not in cat:
            raise ParameterError(
                f"{where}: {name}: unknown parameter; expected description, base or a catalogue "
                f"parameter ({', '.join(cat)})"
            )
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"{where}: {name}: expected a number, got {value!r}")
        problem = cat[name].check(value)
        if problem is not None:
            raise ParameterError(f"{where}: {name}: {problem}")
        values[name] = float(value)
    return ParameterSetFile(path, base, description, values)


def _set_values(set_name: str) -> dict[str, float]:
    """The values a set (bundled or a file) gives on top of the catalogue defaults."""
    sets = _catalogue_data()["sets"]
    if is_parameter_set_file(set_name):
        file = read_parameter_set_file(set_name)
        return {**_set_values(file.base), **file.values}
    if set_name not in sets:
        raise ParameterError(
            f"unknown parameter set {set_name!r}; expected one of {', '.join(sets)} or a "
            f"parameter set file (*.toml)"
        )
    return {n: float(v) for n, v in sets[set_name].items() if n != "description"}


def parameter_values(
    set_name: str = "table1", overrides: Mapping[str, float] | None = None, block: str | None = None
) -> dict[str, float]:
    """Values of a set with single-parameter overrides, optionally for one block only.

    ``set_name`` is a bundled set or a parameter set file (``*.toml``,
    :func:`read_parameter_set_file`; a relative path is relative to the current folder).
    Raises :class:`ParameterError` for an unknown set or parameter name or a bad set file.
    """
    cat = catalogue()
    values = {name: p.value for name, p in cat.items()}
    values.update(_set_values(set_name))
    for name, value in (overrides or {}).items():
        if name not in cat:
            raise ParameterError(f"unknown parameter {name!r}; expected one of {', '.join(cat)}")
        values[name] = float(value)
    if block is not None:
        if block not in BLOCKS:
            raise ParameterError(f"unknown block {block!r}; expected one of {', '.join(BLOCKS)}")
        values = {n: v for n, v in values.items() if cat[n].block == block}
    return values
