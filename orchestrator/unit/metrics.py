"""The paper's metrics as plain functions on sampled signals (numpy arrays).

Times in [s]; speeds and heads in the formulation's own values (deviation or per-unit);
displacements in whatever unit they are given (the summary passes metres, reports mm).
"""

from __future__ import annotations

import math
from decimal import ROUND_HALF_UP, Decimal

import numpy as np

SPEED_RISE_LIMIT = 0.45
"""NB/T 10342-2019: maximum speed rise Δn_max ≤ 45 % at load rejection."""
HEAD_RISE_LIMIT = 0.30
"""NB/T 10342-2019: maximum head (pressure) rise ΔH_max ≤ 30 % at load rejection."""
NOISE = Decimal("1e-12")
"""Rises are taken to 12 decimals before they are rounded to the resolution: a rise computed
as 1.305 - 1.0 = 0.30499999999999994 is the tie 30.5 %, not 30.49999... % (far below any
physical resolution)."""


WINDOW_TOLERANCE = 1e-6
"""A sample this fraction of the sample spacing outside a window's end still belongs to it:
the grid t_k = k·Δt is not exact in binary (1495 × 0.01 = 14.950000000000001 > 14.95)."""


def window(t: np.ndarray, start: float | None = None, stop: float | None = None) -> np.ndarray:
    """Boolean mask of samples with start ≤ t ≤ stop (open ends if ``None``), each end taken
    with a tolerance of :data:`WINDOW_TOLERANCE` of the mean sample spacing."""
    mask = np.ones(t.shape, dtype=bool)
    tol = WINDOW_TOLERANCE * float(t[-1] - t[0]) / (t.size - 1) if t.size > 1 else 0.0
    if start is not None:
        mask &= t >= start - tol
    if stop is not None:
        mask &= t <= stop + tol
    return mask


def peak(
    t: np.ndarray, x: np.ndarray, start: float | None = None, stop: float | None = None
) -> tuple[float, float]:
    """Maximum of x over [start, stop] and its (first) time [s]; (nan, nan) if no sample."""
    mask = window(t, start, stop)
    if not mask.any():
        return math.nan, math.nan
    tw, xw = t[mask], x[mask]
    i = int(np.argmax(xw))
    return float(xw[i]), float(tw[i])


def refined_max(a: np.ndarray) -> float:
    """Maximum of a sampled smooth signal, refined by the parabola through the largest sample
    and its two neighbours (nan for an empty array).

    An oscillation sampled n times per period has its sampled maximum low by up to
    1 − cos(π/n) (1 % at n = 22); the parabola cuts this to O(n⁻⁴). At the ends of the record,
    or where the samples are not a local maximum, the largest sample itself is returned.
    """
    if not a.size:
        return math.nan
    i = int(np.argmax(a))
    if 0 < i < a.size - 1:
        left, mid, right = float(a[i - 1]), float(a[i]), float(a[i + 1])
        curvature = left - 2.0 * mid + right
        if curvature < 0.0:
            return mid - (right - left) ** 2 / (8.0 * curvature)
    return float(a[i])


def max_abs(x: np.ndarray, refine: bool = True) -> float:
    """max |x|, refined between samples (:func:`refined_max`) unless ``refine`` is False."""
    a = np.abs(x)
    if not refine:
        return float(np.max(a)) if a.size else math.nan
    return refined_max(a)


def radial_max(x: np.ndarray, y: np.ndarray, refine: bool = True) -> float:
    """Maximum radial amplitude max √(x² + y²), refined between samples unless ``refine`` is
    False (nan for empty arrays)."""
    r = np.hypot(x, y)
    if not refine:
        return float(np.max(r)) if r.size else math.nan
    return refined_max(r)


def amplitudes(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    start: float | None = None,
    stop: float | None = None,
    refine: bool = True,
) -> tuple[float, float, float]:
    """(max |x|, max |y|, max √(x²+y²)) over [start, stop], refined between samples."""
    mask = window(t, start, stop)
    return (
        max_abs(x[mask], refine),
        max_abs(y[mask], refine),
        radial_max(x[mask], y[mask], refine),
    )


def settled_window(t: np.ndarray, duration: float = 5.0) -> tuple[float, float]:
    """The last ``duration`` seconds of the record: (t_end − duration, t_end)."""
    end = float(t[-1])
    return end - duration, end


def relative_change(value: float, reference: float) -> float:
    """(value − reference)/reference (nan if the reference is 0)."""
    return (value - reference) / reference if reference else math.nan


def response_time(
    t: np.ndarray, x: np.ndarray, t_step: float, reference: float, band: float = 0.02
) -> float:
    """Settling time after a disturbance at ``t_step`` [s].

    The deviation d = |x − reference| is compared with a band of ``band`` × its peak after
    ``t_step``. Returns (time at which d last re-enters the band, linearly interpolated
    between samples) − t_step; 0 if d never leaves the band; nan if d is still outside the band
    at the last sample (not settled) or there is no sample after ``t_step``.
    """
    mask = t >= t_step
    tw, d = t[mask], np.abs(x[mask] - reference)
    if tw.size == 0:
        return math.nan
    limit = band * float(np.max(d))
    outside = np.nonzero(d > limit)[0]
    if outside.size == 0:
        return 0.0
    i = int(outside[-1])
    if i == tw.size - 1:
        return math.nan
    d0, d1 = d[i], d[i + 1]
    frac = (d0 - limit) / (d0 - d1) if d0 != d1 else 1.0
    return float(tw[i] + frac * (tw[i + 1] - tw[i]) - t_step)


def _decimal(value: float) -> Decimal:
    """``value`` as a decimal taken to 12 decimals (:data:`NOISE`)."""
    return Decimal(float(value)).quantize(NOISE, rounding=ROUND_HALF_UP)


def _round_half_up(value: float, resolution: float) -> Decimal:
    x = _decimal(value)
    if not resolution > 0.0:
        return x
    step = Decimal(repr(float(resolution)))
    return (x / step).to_integral_value(rounding=ROUND_HALF_UP) * step


def round_half_up(value: float, resolution: float) -> float:
    """``value`` rounded to the nearest whole multiple of ``resolution``, a tie rounded up
    (away from zero: 0.305 -> 0.31 and 0.295 -> 0.30 at 0.01), in decimal arithmetic on the
    value taken to 12 decimals (:data:`NOISE`); ``resolution`` 0 returns ``value`` so taken.

    Python's ``round`` rounds a tie to even (0.305 -> 0.30, 0.315 -> 0.32) and works on the
    binary value, which makes a verdict depend on the last bit of a float."""
    return float(_round_half_up(value, resolution))


def guarantee_check(
    speed_max: float,
    head_max: float,
    rated: float,
    speed_limit: float = SPEED_RISE_LIMIT,
    head_limit: float = HEAD_RISE_LIMIT,
    resolution: float = 0.0,
) -> tuple[float, float, bool]:
    """NB/T 10342-2019 load-rejection guarantee (or a plant's own limits).

    ``rated`` is the rated value of speed and head in the formulation (1 per-unit, 0
    deviation). Returns (speed rise, head rise, passed) with rises as fractions of rated.
    passed = speed rise <= ``speed_limit`` and head rise <= ``head_limit``, the rises first
    rounded half up to ``resolution`` (:func:`round_half_up`; 0.01: whole percent, the
    resolution in which the standard and the paper state the limits and results, so 30.4 %
    passes 30 % and 30.5 % fails; 0: no rounding, a 30.06 % rise fails 30 %). The comparison is
    exact, in decimal, on the rises taken to 12 decimals (1.30 - 1.0 is a 30 % rise).
    """
    speed_rise = speed_max - rated
    head_rise = head_max - rated

    def within(rise: float, limit: float) -> bool:
        return _round_half_up(rise, resolution) <= Decimal(repr(float(limit)))

    passed = within(speed_rise, speed_limit) and within(head_rise, head_limit)
    return speed_rise, head_rise, bool(passed)
