"""A runner's characteristic table, read and checked for the surface-cluster fit
(``hydrocosim turbine fit``, docs/turbine.md, Your own runner).

Two inputs: per-unit of the rated point (columns ``opening, speed, head, flow, torque``: Y, X,
H, Q, M), or unit quantities (``opening, n11, Q11, M11``) with the runner's size and rated
point in a small TOML file beside it (``D`` [m], ``n_r`` [rpm], ``H_r`` [m]; optionally
``Q_r`` [m^3/s], ``M_r`` [N m] and the per-unit ``heads`` to expand to), converted through the
affinity laws n11 = n D/sqrt(H), Q11 = Q/(D^2 sqrt(H)), M11 = M/(D^3 H).

Every problem is one line naming the file, the row (data rows counted from 1 below the header,
with the file's line) and the column: :class:`CharacteristicError` (exit 2).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ScenarioError

PER_UNIT_COLUMNS = ("opening", "speed", "head", "flow", "torque")
"""Columns of a per-unit table: Y, X, H, Q, M of the rated point."""
UNIT_COLUMNS = ("opening", "n11", "Q11", "M11")
"""Columns of a unit-quantity table: Y (per unit of the rated opening), n11 [rpm m^0.5],
Q11 [m^0.5/s], M11 [N/m^2]."""
DEFAULT_HEADS = (0.8, 0.9, 1.0, 1.1, 1.2)
"""Per-unit heads at which a unit-quantity table is expanded (the head must vary for e_h and
e_qh)."""
MAX_TABLE_BYTES = 64 << 20
"""Largest characteristic file read (64 MiB)."""


class CharacteristicError(ScenarioError):
    """A characteristic table (or its rated-point file) that cannot be fitted; the field names
    the row and column, or the key."""


def row_field(row: int, column: str) -> str:
    """How a message names a cell: ``row 7 (line 8), column flow`` (data row 7 below the
    header line)."""
    return f"row {row} (line {row + 1}), column {column}"


@dataclass(frozen=True)
class RatedPoint:
    """The runner's size and rated point, for a unit-quantity table."""

    D: float
    """Runner diameter [m]."""
    n_r: float
    """Rated speed [rpm]."""
    H_r: float
    """Rated net head [m]."""
    Q_r: float | None = None
    """Rated flow [m^3/s]; default the table's at the rated opening and n11."""
    M_r: float | None = None
    """Rated torque [N m]; default the table's at the rated opening and n11."""
    heads: tuple[float, ...] = DEFAULT_HEADS
    """Per-unit heads H/H_r to expand the table to."""

    @property
    def n11(self) -> float:
        """Rated unit speed n11_r = n_r D/sqrt(H_r)."""
        return self.n_r * self.D / math.sqrt(self.H_r)


def read_rated_point(path: Path | str) -> RatedPoint:
    """The rated-point TOML of a unit-quantity table; :class:`CharacteristicError` naming the
    file and key."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise CharacteristicError(
            str(path), "(file)", "file does not exist; a unit-quantity table (n11, Q11, M11) "
            "needs the runner's D, n_r and H_r in a TOML file beside it"
        ) from None  # fmt: skip
    except (tomllib.TOMLDecodeError, OSError, UnicodeDecodeError) as exc:
        raise CharacteristicError(str(path), "(syntax)", f"not valid TOML: {exc}") from None
    known = {"D": "m", "n_r": "rpm", "H_r": "m", "Q_r": "m^3/s", "M_r": "N m"}
    values: dict[str, float] = {}
    for key, value in data.items():
        if key == "heads":
            continue
        if key not in known:
            raise CharacteristicError(
                str(path), key, f"unknown key; expected {', '.join(known)} or heads"
            )
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise CharacteristicError(str(path), key, f"expected a number, got {value!r}")
        if not (math.isfinite(value) and value > 0.0):
            raise CharacteristicError(
                str(path), key, f"expected a number > 0 {known[key]}, got {value!r}"
            )
        values[key] = float(value)
    for key in ("D", "n_r", "H_r"):
        if key not in values:
            raise CharacteristicError(str(path), key, f"required ({known[key]})")
    heads = data.get("heads", list(DEFAULT_HEADS))
    if (
        not isinstance(heads, list)
        or len(heads) < 2
        or not all(isinstance(h, int | float) and not isinstance(h, bool) for h in heads)
        or not all(math.isfinite(h) and h > 0.0 for h in heads)
        or len(set(heads)) < 2
    ):
        raise CharacteristicError(
            str(path), "heads", f"expected at least two distinct per-unit heads > 0, got {heads!r}"
        )
    return RatedPoint(heads=tuple(float(h) for h in heads), **values)


def _numbers(frame: pd.DataFrame, column: str, name: str) -> np.ndarray:
    """The column as floats; the first cell that is not a finite number is refused."""
    series = frame[column]
    if series.dtype == object:
        series = series.astype(str).str.strip()
    values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
    bad = np.nonzero(~np.isfinite(values))[0]
    if bad.size:
        i = int(bad[0])
        got = series.iloc[i]
        what = "an empty cell" if got == "" else repr(got)
        raise CharacteristicError(
            name, row_field(i + 1, column), f"expected a finite number, got {what}"
        )
    return values


def _read_csv(path: Path) -> pd.DataFrame:
    name = str(path)
    try:
        if not path.is_file():
            raise CharacteristicError(name, "(file)", "file does not exist or is not a file")
        if path.stat().st_size > MAX_TABLE_BYTES:
            raise CharacteristicError(name, "(file)", f"expected at most {MAX_TABLE_BYTES} bytes")
        frame = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except pd.errors.EmptyDataError:
        raise CharacteristicError(
            name, "(file)", "the file is empty; expected a header line"
        ) from None
    except pd.errors.ParserError as exc:
        raise CharacteristicError(name, "(syntax)", f"not a CSV table: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CharacteristicError(name, "(file)", f"cannot read: {exc}") from None
    frame.columns = [str(c).strip() for c in frame.columns]
    return frame


def _check_openings(name: str, opening: np.ndarray) -> None:
    """Rows grouped by opening, in order (non-decreasing or non-increasing), in [0, 2]."""
    outside = np.nonzero((opening < 0.0) | (opening > 2.0))[0]
    if outside.size:
        i = int(outside[0])
        raise CharacteristicError(
            name, row_field(i + 1, "opening"),
            f"expected a per-unit opening in [0, 2] (1 = rated), got {opening[i]:g}",
        )  # fmt: skip
    steps = np.diff(opening)
    direction = np.sign(steps[np.nonzero(steps)[0][0]]) if np.any(steps) else 1.0
    against = np.nonzero(steps * direction < 0.0)[0]
    if against.size:
        i = int(against[0]) + 1
        order = "non-decreasing" if direction > 0 else "non-increasing"
        raise CharacteristicError(
            name, row_field(i + 1, "opening"),
            f"expected the openings in order ({order}, the rows grouped by opening), got "
            f"{opening[i]:g} after {opening[i - 1]:g}",
        )  # fmt: skip


def _columns(frame: pd.DataFrame, name: str) -> tuple[str, ...]:
    columns = set(frame.columns)
    wanted = UNIT_COLUMNS if {"n11", "Q11", "M11"} & columns else PER_UNIT_COLUMNS
    for column in wanted:
        if column not in columns:
            raise CharacteristicError(
                name, f"column {column}",
                f"missing; expected the columns {', '.join(PER_UNIT_COLUMNS)} (per unit of the "
                f"rated point) or {', '.join(UNIT_COLUMNS)} (unit quantities), got "
                f"{', '.join(frame.columns)}",
            )  # fmt: skip
    return wanted


@dataclass(frozen=True)
class RunnerTable:
    """A characteristic as the fit takes it: per-unit rows Y, X, H, Q, M."""

    frame: pd.DataFrame
    """Columns ``opening, speed, head, flow, torque`` (and ``row``, the source row)."""
    source: Path | None
    """The file read, if any."""
    kind: str
    """``per-unit`` or ``unit`` (converted through the affinity laws)."""
    rated: RatedPoint | None = None
    """The rated point of a unit-quantity table."""


def read_runner_table(path: Path | str, rated_file: Path | str | None = None) -> RunnerTable:
    """Read and check a characteristic table (per-unit, or unit quantities with the rated
    point in ``rated_file``, default the ``.toml`` of the same name beside it)."""
    path = Path(path)
    name = str(path)
    frame = _read_csv(path)
    wanted = _columns(frame, name)
    if len(frame) < 2:
        raise CharacteristicError(name, "(file)", f"{len(frame)} data rows; expected a table")
    values = {c: _numbers(frame, c, name) for c in wanted}
    _check_openings(name, values["opening"])
    rows = np.arange(1, len(frame) + 1)
    if wanted == PER_UNIT_COLUMNS:
        bad = np.nonzero(values["head"] <= 0.0)[0]
        if bad.size:
            i = int(bad[0])
            raise CharacteristicError(
                name, row_field(i + 1, "head"), f"expected a head > 0 pu, got {values['head'][i]:g}"
            )
        data = pd.DataFrame({c: values[c] for c in PER_UNIT_COLUMNS})
        data["row"] = rows
        return RunnerTable(data, path, "per-unit")
    rated = read_rated_point(Path(rated_file) if rated_file else path.with_suffix(".toml"))
    return RunnerTable(to_per_unit(values, rated, name), path, "unit", rated)


def to_per_unit(
    values: dict[str, np.ndarray], rated: RatedPoint, name: str = "<table>"
) -> pd.DataFrame:
    """A unit-quantity table (``opening, n11, Q11, M11``) as per-unit rows at each of the
    rated point's ``heads``, by the affinity laws: X = (n11/n11_r) sqrt(H), Q = (Q11/Q11_r)
    sqrt(H), M = (M11/M11_r) H, with Q11_r, M11_r of the rated point (given, or the table's
    at opening 1 and n11_r, a cubic spline along n11)."""
    from scipy.interpolate import make_interp_spline

    opening, n11 = values["opening"], values["n11"]
    bad = np.nonzero(n11 < 0.0)[0]
    if bad.size:
        i = int(bad[0])
        raise CharacteristicError(
            name, row_field(i + 1, "n11"), f"expected n11 >= 0, got {n11[i]:g}"
        )
    n11_r = rated.n11
    at_rated = np.nonzero(np.abs(opening - 1.0) <= 1e-12)[0]
    unit_rated = {}
    for column, given, scale in (
        ("Q11", rated.Q_r, rated.D**2 * math.sqrt(rated.H_r)),
        ("M11", rated.M_r, rated.D**3 * rated.H_r),
    ):
        if given is not None:
            unit_rated[column] = given / scale
            continue
        x, y = n11[at_rated], values[column][at_rated]
        order = np.argsort(x)
        x, y = x[order], y[order]
        if at_rated.size < 2 or np.any(np.diff(x) <= 0.0) or not x[0] <= n11_r <= x[-1]:
            span = f"{x[0]:g} to {x[-1]:g}" if at_rated.size else "no rows"
            raise CharacteristicError(
                name, "column n11",
                f"the rated point n11_r = n_r D/sqrt(H_r) = {n11_r:.6g} at opening 1 must lie "
                f"within the rows of opening 1 (n11 {span}, distinct), or give Q_r and M_r in "
                "the rated-point file",
            )  # fmt: skip
        unit_rated[column] = float(make_interp_spline(x, y, k=min(3, x.size - 1))(n11_r))
    for column, value in unit_rated.items():
        if not value > 0.0:
            raise CharacteristicError(
                name, f"column {column}", f"expected a rated {column} > 0, got {value:g}"
            )
    parts = []
    for head in rated.heads:
        root = math.sqrt(head)
        parts.append(
            pd.DataFrame(
                {
                    "opening": opening,
                    "speed": n11 / n11_r * root,
                    "head": np.full(opening.shape, head),
                    "flow": values["Q11"] / unit_rated["Q11"] * root,
                    "torque": values["M11"] / unit_rated["M11"] * head,
                    "row": np.arange(1, opening.size + 1),
                }
            )
        )
    frame = pd.concat(parts, ignore_index=True)
    return frame.sort_values(["opening", "row", "head"], kind="stable", ignore_index=True)


def per_unit_table(frame: pd.DataFrame, name: str = "<table>") -> RunnerTable:
    """A per-unit table given as a DataFrame (columns ``opening, speed, head, flow, torque``),
    checked as a file would be."""
    if _columns(frame, name) != PER_UNIT_COLUMNS:
        raise CharacteristicError(name, "(table)", "expected the per-unit columns")
    values = {c: _numbers(frame, c, name) for c in PER_UNIT_COLUMNS}
    _check_openings(name, values["opening"])
    data = pd.DataFrame(values)
    data["row"] = np.arange(1, len(data) + 1)
    return RunnerTable(data, None, "per-unit")
