"""The paper's surface-cluster method on a runner's characteristic: the coefficients of Eq. 2
fitted to a per-unit table (docs/turbine.md, Fitting a characteristic).

Along the path a-b-c-d of Eq. 1 from the rated point the per-unit surfaces of the model
(:func:`hydrocosim.fmus.physics.turbine.steady_characteristic`) are linear in the coefficients
once the region limits y_b1, y_b2 and the speed factor c_yx are fixed:

* flow, with the rated point steady (e_qy0 = 1 - e_qx - e_qy1/2):
  Q - Y = e_qx (X - Y) + e_qy1 (Y^2 - Y)/2 + e_qh0 (H - 1) + e_qh1 Y (H - 1);
* torque: M - 1 = e_x1 (X^2 - 1)/2 + e_x0 (X - 1) + e_h1 (Y H - 1)
  + (1 - c_yx X) sum_k c_yk L_k(Y), with L_k(Y) the signed length of region k on b-c,
  from 1 to Y (the integral of the piecewise c(y), region offsets D included).

The torque is fitted with c_yk and c_yx c_yk as nine free coefficients (one least-squares
solve, ``numpy.linalg.lstsq``), c_yx taken from the second set against the first, and the
model itself then fitted from there (``scipy.optimize.least_squares``): exact on a table made
by the model. ``regions="auto:3"`` chooses the limits that minimise the torque residual: every
pair of candidate limits (the table's openings and the midpoints between them), then
Nelder-Mead (``scipy.optimize.minimize``) from the best pair.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hydrocosim.fmus.physics.formulation import PER_UNIT
from hydrocosim.fmus.physics.parameters import catalogue
from hydrocosim.fmus.physics.turbine import SurfaceCluster, steady_characteristic

from .runner_table import CharacteristicError, RunnerTable, per_unit_table

REGION_COUNT = 3
"""Opening regions of the surface cluster (c_y1, c_y2, c_y3)."""
MIN_OPENINGS_PER_REGION = 2
"""Fewest distinct openings in a region: the torque's slope in the opening needs two."""
Regions = tuple[float, float] | str
"""Region limits (y_b1, y_b2), or ``"auto:3"`` to choose them."""


class Undetermined(ValueError):
    """The table does not determine the surfaces (too few speeds, heads or openings)."""


def parse_regions(text: str) -> Regions:
    """``--regions``: ``"0.6,0.85"`` or ``"auto:3"`` (``"auto"`` too); ``ValueError`` with what
    was expected."""
    text = text.strip()
    if text in ("auto", f"auto:{REGION_COUNT}"):
        return f"auto:{REGION_COUNT}"
    if text.startswith("auto:"):
        raise ValueError(
            f"the surface-cluster turbine has {REGION_COUNT} opening regions: expected "
            f"auto:{REGION_COUNT}, got {text!r}"
        )
    try:
        limits = tuple(float(part) for part in text.split(","))
    except ValueError:
        raise ValueError(f"expected two limits 'y_b1,y_b2' or auto:3, got {text!r}") from None
    if len(limits) != 2 or not 0.0 < limits[0] < limits[1] < 1.0:
        raise ValueError(f"expected two limits 0 < y_b1 < y_b2 < 1, got {text!r}")
    return (limits[0], limits[1])


def region_lengths(opening: np.ndarray, limits: tuple[float, float]) -> np.ndarray:
    """L_k(Y): the signed length of each region on the path b-c from Y = 1 to Y (n x 3)."""
    edges = [-math.inf, limits[0], limits[1], math.inf]
    return np.column_stack(
        [
            np.clip(opening, edges[k], edges[k + 1]) - np.clip(1.0, edges[k], edges[k + 1])
            for k in range(REGION_COUNT)
        ]
    )


def region_index(opening: np.ndarray, limits: tuple[float, float]) -> np.ndarray:
    """Region 1, 2, 3 of each opening (as c_y1, c_y2, c_y3)."""
    return 1 + (opening >= limits[0]).astype(int) + (opening >= limits[1]).astype(int)


def _torque_columns(t: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    X, Y, H = (t[c].to_numpy() for c in ("speed", "opening", "head"))
    fixed = np.column_stack([0.5 * (X * X - 1.0), X - 1.0, Y * H - 1.0])
    return fixed, X, t["torque"].to_numpy() - 1.0


def _linear_torque(t: pd.DataFrame, limits: tuple[float, float]) -> tuple[np.ndarray, float, int]:
    """The nine-coefficient linear fit: (coefficients, residual sum of squares, rank)."""
    fixed, X, target = _torque_columns(t)
    L = region_lengths(t["opening"].to_numpy(), limits)
    A = np.column_stack([fixed, L, -X[:, None] * L])
    coef, _, rank, _ = np.linalg.lstsq(A, target, rcond=None)
    return coef, float(np.sum((A @ coef - target) ** 2)), int(rank)


def _torque_model(p: np.ndarray, fixed: np.ndarray, X: np.ndarray, L: np.ndarray) -> np.ndarray:
    """M - 1 of the coefficients p = (e_x1, e_x0, e_h1, c_y1, c_y2, c_y3, c_yx)."""
    return fixed @ p[:3] + (1.0 - p[6] * X) * (L @ p[3:6])


def fit_torque(t: pd.DataFrame, limits: tuple[float, float]) -> dict[str, float]:
    """e_x1, e_x0, e_h1, c_y1..3 and c_yx of the torque surface for given region limits."""
    from scipy.optimize import least_squares

    coef, _, rank = _linear_torque(t, limits)
    if rank < 9:
        raise Undetermined(f"the torque surface is not determined (rank {rank} of 9)")
    c, beta = coef[3:6], coef[6:9]
    c_yx = float(beta @ c / (c @ c))
    fixed, X, target = _torque_columns(t)
    L = region_lengths(t["opening"].to_numpy(), limits)
    start = np.linalg.lstsq(
        np.column_stack([fixed, (1.0 - c_yx * X)[:, None] * L]), target, rcond=None
    )[0]
    solution = least_squares(
        lambda p: _torque_model(p, fixed, X, L) - target,
        np.append(start, c_yx),
        method="lm",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    )
    names = ("e_x1", "e_x0", "e_h1", "c_y1", "c_y2", "c_y3", "c_yx")
    return dict(zip(names, (float(v) for v in solution.x), strict=True))


def fit_flow(t: pd.DataFrame) -> dict[str, float]:
    """e_qx, e_qy0, e_qy1, e_qh0, e_qh1 of the flow surface, the rated point held steady."""
    X, Y, H, Q = (t[c].to_numpy() for c in ("speed", "opening", "head", "flow"))
    A = np.column_stack([X - Y, 0.5 * (Y * Y - Y), H - 1.0, Y * (H - 1.0)])
    coef, _, rank, _ = np.linalg.lstsq(A, Q - Y, rcond=None)
    if rank < 4:
        raise Undetermined(f"the flow surface is not determined (rank {rank} of 4)")
    e_qx, e_qy1, e_qh0, e_qh1 = (float(v) for v in coef)
    return {
        "e_qx": e_qx,
        "e_qy0": 1.0 - e_qx - 0.5 * e_qy1,
        "e_qy1": e_qy1,
        "e_qh0": e_qh0,
        "e_qh1": e_qh1,
    }


def _usable(opening: np.ndarray, limits: tuple[float, float]) -> bool:
    regions = region_index(opening, limits)
    return all(
        np.unique(opening[regions == k]).size >= MIN_OPENINGS_PER_REGION
        for k in range(1, REGION_COUNT + 1)
    )


def choose_limits(t: pd.DataFrame) -> tuple[float, float]:
    """The region limits in (0, 1) with the least torque residual (see the module)."""
    from scipy.optimize import minimize

    opening = t["opening"].to_numpy()
    levels = np.unique(opening)
    candidates = np.unique(np.concatenate([levels, 0.5 * (levels[1:] + levels[:-1])]))
    candidates = candidates[(candidates > 0.0) & (candidates < 1.0)]
    best, best_ss, rank = None, math.inf, None
    for i, b1 in enumerate(candidates):
        for b2 in candidates[i + 1 :]:
            if not _usable(opening, (b1, b2)):
                continue
            _, ss, rank = _linear_torque(t, (b1, b2))
            if rank == 9 and ss < best_ss:
                best, best_ss = (float(b1), float(b2)), ss
    if best is None and rank is not None:
        raise Undetermined(f"the torque surface is not determined (rank {rank} of 9)")
    if best is None:
        raise ValueError(
            f"no region limits leave {MIN_OPENINGS_PER_REGION} openings in each of the "
            f"{REGION_COUNT} regions"
        )

    def residual(b: np.ndarray) -> float:
        limits = (float(b[0]), float(b[1]))
        if not 0.0 < limits[0] < limits[1] < 1.0 or not _usable(opening, limits):
            return math.inf
        return _linear_torque(t, limits)[1]

    spacing = float(np.min(np.diff(levels))) if levels.size > 1 else 0.05
    start = np.array(best)
    simplex = np.array(
        [start, start + np.array([0.5, 0.0]) * spacing, start + np.array([0.0, 0.5]) * spacing]
    )
    result = minimize(
        residual,
        start,
        method="Nelder-Mead",
        # converged when the limits move less than 1e-13 and the residual by a few ulps
        options={
            "initial_simplex": simplex,
            "xatol": 1e-13,
            "fatol": 1e-20 + 1e-14 * best_ss,
            "maxiter": 2000,
        },
    )
    if result.fun <= best_ss:
        return (float(result.x[0]), float(result.x[1]))
    return best


@dataclass(frozen=True)
class RegionSummary:
    """How well the surfaces fit the rows of one opening region."""

    region: int
    """1, 2, 3 (c_y1, c_y2, c_y3)."""
    openings: tuple[float, float]
    """The region's range of openings [from, to) [pu]."""
    rows: int
    """Table rows in the region."""
    torque_rms: float
    """Root mean square of the torque residual [pu]."""
    torque_max: float
    """Largest |torque residual| [pu]."""
    flow_rms: float
    """Root mean square of the flow residual [pu]."""
    flow_max: float
    """Largest |flow residual| [pu]."""


@dataclass(frozen=True)
class TurbineFit:
    """The fitted runner, its table with the fitted surfaces, and how they fit."""

    runner: SurfaceCluster
    """The coefficients of Eq. 2."""
    table: pd.DataFrame
    """The per-unit rows with ``region``, ``torque_fit``, ``flow_fit``, ``torque_residual``
    and ``flow_residual`` (fit minus data)."""
    regions_chosen: bool
    """The region limits were chosen by the fit (``auto:3``), not given."""
    source: Path | None = None
    """The characteristic file."""
    kind: str = "per-unit"
    """The input: ``per-unit`` or ``unit`` quantities."""

    def region_summaries(self) -> list[RegionSummary]:
        """One :class:`RegionSummary` per opening region."""
        edges = [-math.inf, *self.runner.region_limits, math.inf]
        out = []
        for k in range(1, REGION_COUNT + 1):
            rows = self.table[self.table["region"] == k]
            tr, fr = rows["torque_residual"].to_numpy(), rows["flow_residual"].to_numpy()

            def rms(a: np.ndarray) -> float:
                return float(np.sqrt(np.mean(a * a))) if a.size else math.nan

            def peak(a: np.ndarray) -> float:
                return float(np.max(np.abs(a))) if a.size else math.nan

            span = (max(edges[k - 1], 0.0), edges[k])
            out.append(RegionSummary(k, span, len(rows), rms(tr), peak(tr), rms(fr), peak(fr)))
        return out

    @property
    def torque_rms(self) -> float:
        """Root mean square of the torque residual over the table [pu]."""
        return float(np.sqrt(np.mean(self.table["torque_residual"].to_numpy() ** 2)))

    @property
    def flow_rms(self) -> float:
        """Root mean square of the flow residual over the table [pu]."""
        return float(np.sqrt(np.mean(self.table["flow_residual"].to_numpy() ** 2)))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: the coefficients, the limits and how they were set, the residuals."""
        return {
            "source": None if self.source is None else str(self.source),
            "input": self.kind,
            "rows": len(self.table),
            "regions": "auto:3" if self.regions_chosen else "given",
            "coefficients": self.runner.as_dict(),
            "torque_rms": self.torque_rms,
            "flow_rms": self.flow_rms,
            "by_region": [_json_safe(vars(s)) for s in self.region_summaries()],
        }

    def parameter_set_text(self, base: str = "table1", description: str | None = None) -> str:
        """The parameter set file (TOML) of the fitted runner on top of the set ``base``."""
        source = self.source.name if self.source is not None else "a table"
        limits = ", ".join(f"{b:.6g}" for b in self.runner.region_limits)
        how = "chosen by the fit" if self.regions_chosen else "given"
        text = description or f"Surface-cluster turbine fitted to {source}"
        lines = [
            "# hydrocosim parameter set: the coefficients of Eq. 2 fitted to a runner's",
            f"# characteristic by `hydrocosim turbine fit` ({source}, {len(self.table)} rows;",
            f"# region limits {limits} {how}; rms residual torque {self.torque_rms:.3g},",
            f"# flow {self.flow_rms:.3g} pu). Use: --parameter-set FILE or",
            "# [scenario] parameter_set = FILE (docs/turbine.md).",
            f"description = {_toml_string(text)}",
            f"base = {_toml_string(base)}",
            *(f"{name} = {value!r}" for name, value in self.runner.as_dict().items()),
        ]
        return "\n".join(lines) + "\n"


def _json_safe(values: dict[str, Any]) -> dict[str, Any]:
    """Infinite or NaN numbers as None (JSON has neither)."""

    def safe(v: Any) -> Any:
        if isinstance(v, tuple):
            return [safe(x) for x in v]
        return None if isinstance(v, float) and not math.isfinite(v) else v

    return {k: safe(v) for k, v in values.items()}


def _toml_string(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", " ")
    return f'"{escaped}"'


def _too_few(table: RunnerTable, limits: tuple[float, float]) -> None:
    """Refuse a region with fewer than two openings, naming its rows."""
    t = table.frame
    regions = region_index(t["opening"].to_numpy(), limits)
    edges = [0.0, *limits, math.inf]
    for k in range(1, REGION_COUNT + 1):
        rows = t[regions == k]
        openings = np.unique(rows["opening"].to_numpy())
        if openings.size >= MIN_OPENINGS_PER_REGION:
            continue
        span = f"{edges[k - 1]:g} <= opening" + (f" < {edges[k]:g}" if k < REGION_COUNT else "")
        where = (
            f"rows {int(rows['row'].min())}-{int(rows['row'].max())}, column opening"
            if len(rows)
            else "column opening"
        )
        raise CharacteristicError(
            _name(table),
            where,
            f"region {k} ({span}) has {len(rows)} rows at {openings.size} openings; expected "
            f"at least {MIN_OPENINGS_PER_REGION} openings in each of the {REGION_COUNT} regions",
        )


def _name(table: RunnerTable) -> str:
    return str(table.source) if table.source is not None else "<table>"


def _undetermined(table: RunnerTable, exc: ValueError) -> CharacteristicError:
    t = table.frame
    counts = {c: np.unique(t[c].to_numpy()).size for c in ("speed", "head", "opening")}
    need = {"speed": 3, "head": 2, "opening": 2 * REGION_COUNT}
    short = [c for c in need if counts[c] < need[c]]
    field = f"column {short[0]}" if short else "(table)"
    detail = ", ".join(f"{counts[c]} {c}s (at least {need[c]})" for c in need)
    return CharacteristicError(_name(table), field, f"{exc}: the table has {detail}")


def fit_surface_cluster(
    table: RunnerTable | pd.DataFrame, regions: Regions = "auto:3"
) -> TurbineFit:
    """Fit the coefficients of Eq. 2 to a per-unit characteristic (docs/turbine.md).

    Parameters
    ----------
    table : a :class:`~.runner_table.RunnerTable` (:func:`~.runner_table.read_runner_table`)
        or a DataFrame with the columns ``opening, speed, head, flow, torque`` [pu]
    regions : the region limits (y_b1, y_b2), or ``"auto:3"`` to choose them

    Returns
    -------
    TurbineFit

    Raises :class:`~.runner_table.CharacteristicError` (exit 2) for too few openings in a
    region, a table that does not determine the surfaces, or coefficients the turbine
    refuses (out of their ranges, singular, unsteady).
    """
    if isinstance(table, pd.DataFrame):
        table = per_unit_table(table)
    t = table.frame
    if isinstance(regions, str):
        try:
            parse_regions(regions)
            limits = choose_limits(t)
        except Undetermined as exc:
            raise _undetermined(table, exc) from None
        except ValueError as exc:
            raise CharacteristicError(_name(table), "column opening", str(exc)) from None
    else:
        limits = parse_regions(",".join(repr(float(b)) for b in regions))  # type: ignore[assignment]
        assert isinstance(limits, tuple)
    _too_few(table, limits)
    try:
        coefficients = {**fit_torque(t, limits), **fit_flow(t)}
    except Undetermined as exc:
        raise _undetermined(table, exc) from None
    runner = SurfaceCluster(y_b1=limits[0], y_b2=limits[1], **coefficients)
    _check_fitted(table, runner)
    fitted = [
        steady_characteristic(runner, x, y, h)
        for x, y, h in t[["speed", "opening", "head"]].to_numpy()
    ]
    out = t.copy()
    out["region"] = region_index(t["opening"].to_numpy(), limits)
    out["flow_fit"] = [q for q, _ in fitted]
    out["torque_fit"] = [m for _, m in fitted]
    out["flow_residual"] = out["flow_fit"] - out["flow"]
    out["torque_residual"] = out["torque_fit"] - out["torque"]
    return TurbineFit(runner, out, isinstance(regions, str), table.source, table.kind)


def _check_fitted(table: RunnerTable, runner: SurfaceCluster) -> None:
    """The fitted coefficients must be a runner the turbine takes."""
    cat = catalogue()
    for name, value in runner.as_dict().items():
        problem = cat[name].check(value)
        if problem is not None:
            raise CharacteristicError(
                _name(table),
                "(fit)",
                f"the fitted {name} = {value:.6g} is refused ({problem}): the characteristic "
                f"is not a surface cluster of Eq. 2 in its range",
            )
    refused = runner.problem(PER_UNIT)
    if refused is not None:
        raise CharacteristicError(_name(table), "(fit)", f"the fitted runner is refused: {refused}")
