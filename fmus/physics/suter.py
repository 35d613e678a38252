"""A turbine's complete characteristic in Suter form and its C1 interpolation
(docs/characteristic.md, The Suter table).

With the per-unit flow q = Q/Q_r, speed n = omega/omega_r, head h = H/H_r and torque
m = T/M_r of the rated point, a turbine that obeys the affinity laws has, at each opening Y,

    h = WH(x, Y) (q^2 + n^2),   m = WB(x, Y) (q^2 + n^2),   x = pi + atan2(q, n),

so two functions of one angle describe all four quadrants: x in (pi, 3 pi/2) is turbine
operation (q, n > 0; rated x = 5 pi/4, WH = WB = 1/2), (pi/2, pi) reverse flow at positive
speed, (3 pi/2, 2 pi) reverse speed with positive flow (braking), (0, pi/2) both reversed
(pumping). x = 0 and x = 2 pi are the same point, q = 0 at n < 0; the table is periodic. Its
file is read and checked by :mod:`.suter_file`.

Interpolation, the same in the C kernel (``hc_suter.c``): in x, the monotone piecewise cubic
Hermite interpolant of Fritsch & Carlson (the derivative formula of scipy's
``PchipInterpolator``), made periodic; in the opening, a cubic Hermite interpolant in the
nozzle variable v = 1/Y with the three-point (parabolic) derivatives, which are linear in the
data, so that the interpolant is C1 in (x, Y) together, and linear in v beyond the largest
opening.

References
----------
A. Marchal, G. Flesch, P. Suter, "The calculation of waterhammer problems by means of the
digital computer", Proc. Int. Symp. Water Hammer in Pumped Storage Projects, ASME, 1965.
E. B. Wylie, V. L. Streeter, *Fluid Transients in Systems*, 1993, §10.2 (Suter parameters).
F. N. Fritsch, R. E. Carlson, "Monotone piecewise cubic interpolation", SIAM J. Numer. Anal.
17(2), 238-246, 1980.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

#: Suter angle of the rated point q = n = 1 [rad].
RATED_X = 1.25 * math.pi


def periodic_pchip_slopes(x: Sequence[float], f: Sequence[float]) -> list[float]:
    """Node derivatives of the periodic monotone cubic Hermite interpolant (Fritsch-Carlson).

    ``x`` runs from x_0 to x_N = x_0 + period with f_N = f_0. At each node the derivative is 0
    where the two neighbouring secants differ in sign (or one is 0), else their weighted
    harmonic mean (w1 + w2)/(w1/d_l + w2/d_r) with w1 = 2 h_r + h_l, w2 = h_r + 2 h_l; node 0
    and node N take the secants on both sides of the period's seam.
    """
    n = len(x) - 1
    h = [x[i + 1] - x[i] for i in range(n)]
    d = [(f[i + 1] - f[i]) / h[i] for i in range(n)]
    out = [0.0] * (n + 1)
    for i in range(n + 1):
        left = n - 1 if i in (0, n) else i - 1
        right = 0 if i in (0, n) else i
        hl, hr, dl, dr = h[left], h[right], d[left], d[right]
        if dl * dr > 0.0:
            w1, w2 = 2.0 * hr + hl, hr + 2.0 * hl
            out[i] = (w1 + w2) / (w1 / dl + w2 / dr)
    return out


def hermite(t: float, h: float, f0: float, f1: float, d0: float, d1: float) -> tuple[float, float]:
    """Cubic Hermite value and derivative at t = (x - x_0)/h in [0, 1] of an interval of width h
    with end values f0, f1 and end derivatives d0, d1."""
    s = 1.0 - t
    value = (1.0 + 2.0 * t) * s * s * f0 + t * t * (3.0 - 2.0 * t) * f1
    value += h * (t * s * s * d0 - t * t * s * d1)
    slope = 6.0 * t * s * (f1 - f0) / h + (1.0 - 4.0 * t + 3.0 * t * t) * d0
    slope += t * (3.0 * t - 2.0) * d1
    return value, slope


def node_slope_weights(v: Sequence[float], k: int) -> tuple[int, float, float, float]:
    """The derivative at node k of the parabola through three neighbouring nodes of ``v``, as
    weights (first index i, w_i, w_i+1, w_i+2): d_k = w_i g_i + w_i+1 g_i+1 + w_i+2 g_i+2.

    Interior nodes use their two neighbours; the end nodes the two next ones (one-sided); with
    two nodes the derivative is the secant (w_i+2 = 0).
    """
    if len(v) == 2:
        s = 1.0 / (v[1] - v[0])
        return 0, -s, s, 0.0
    i = min(max(k - 1, 0), len(v) - 3)
    h0, h1 = v[i + 1] - v[i], v[i + 2] - v[i + 1]
    if k == i:  # first node, one-sided
        return i, -(2.0 * h0 + h1) / (h0 * (h0 + h1)), (h0 + h1) / (h0 * h1), -h0 / (h1 * (h0 + h1))
    if k == i + 2:  # last node, one-sided
        return i, h1 / (h0 * (h0 + h1)), -(h0 + h1) / (h0 * h1), (2.0 * h1 + h0) / (h1 * (h0 + h1))
    return i, -h1 / (h0 * (h0 + h1)), (h1 - h0) / (h0 * h1), h0 / (h1 * (h0 + h1))


@dataclass(frozen=True)
class SuterTable:
    """A complete characteristic: WH and WB over the x grid, one row per opening.

    The interpolation over the opening runs in the nozzle variable v = 1/Y: the guide vanes set
    the inlet swirl c_u1 = c_m1 cot(alpha1) ~ Q/Y, in which the head is quadratic and the torque
    linear at a fixed x (:mod:`.francis`), so that a few small openings resolve the closing
    vanes, where WH grows as 1/Y^2.
    """

    openings: tuple[float, ...]
    """Openings Y_0 < ... < Y_K-1 [pu], all > 0."""
    x: tuple[float, ...]
    """Suter angles x_0 = 0 < ... < x_N = 2 pi [rad], the same for every opening."""
    WH: tuple[tuple[float, ...], ...]
    """WH[k][i] = h/(q^2 + n^2) at openings[k], x[i] [-]."""
    WB: tuple[tuple[float, ...], ...]
    """WB[k][i] = m/(q^2 + n^2) [-]."""
    source: str = "<table>"
    """Where the table came from (a file name), for messages."""
    dWH: tuple[tuple[float, ...], ...] = field(init=False, repr=False)
    """Node derivatives dWH/dx of each row (periodic PCHIP)."""
    dWB: tuple[tuple[float, ...], ...] = field(init=False, repr=False)
    """Node derivatives dWB/dx of each row."""
    v: tuple[float, ...] = field(init=False, repr=False)
    """Nozzle variable v = 1/Y of the rows, increasing: v[j] = 1/openings[K - 1 - j]."""
    weights: tuple[tuple[int, float, float, float], ...] = field(init=False, repr=False)
    """:func:`node_slope_weights` of every node of v."""

    def __post_init__(self) -> None:
        slopes = [
            tuple(tuple(periodic_pchip_slopes(self.x, row)) for row in rows)
            for rows in (self.WH, self.WB)
        ]
        object.__setattr__(self, "dWH", slopes[0])
        object.__setattr__(self, "dWB", slopes[1])
        v = tuple(1.0 / y for y in reversed(self.openings))
        object.__setattr__(self, "v", v)
        object.__setattr__(self, "weights", tuple(node_slope_weights(v, j) for j in range(len(v))))

    def row_values(self, j: int, i: int, t: float, h: float) -> tuple[float, float, float, float]:
        """(WH, WB, dWH/dx, dWB/dx) of the row of v[j] in x-interval i at fraction t."""
        k = len(self.openings) - 1 - j
        wh, dwh = hermite(
            t, h, self.WH[k][i], self.WH[k][i + 1], self.dWH[k][i], self.dWH[k][i + 1]
        )
        wb, dwb = hermite(
            t, h, self.WB[k][i], self.WB[k][i + 1], self.dWB[k][i], self.dWB[k][i + 1]
        )
        return wh, wb, dwh, dwb

    def values(self, x: float, opening: float) -> tuple[float, float, float, float]:
        """(WH, WB, dWH/dx, dWB/dx) at Suter angle x in [0, 2 pi] and an opening Y >= Y_0.

        Above the largest opening (v below the smallest) the interpolant goes on linearly in
        v = 1/Y with its slope there.
        """
        xs, vs = self.x, self.v
        i = min(max(bisect.bisect_right(xs, x) - 1, 0), len(xs) - 2)
        hx = xs[i + 1] - xs[i]
        tx = (x - xs[i]) / hx
        last = len(vs) - 1
        v = 1.0 / opening
        rows: list[tuple[float, float, float, float] | None] = [None] * len(vs)

        def row(j: int) -> tuple[float, float, float, float]:
            r = rows[j]
            if r is None:
                r = rows[j] = self.row_values(j, i, tx, hx)
            return r

        def slope(j: int, c: int) -> float:
            first, w0, w1, w2 = self.weights[j]
            d = w0 * row(first)[c] + w1 * row(first + 1)[c]
            return d if last == 1 else d + w2 * row(first + 2)[c]

        if v <= vs[0]:
            dv = v - vs[0]
            g = row(0)
            return (
                g[0] + slope(0, 0) * dv,
                g[1] + slope(0, 1) * dv,
                g[2] + slope(0, 2) * dv,
                g[3] + slope(0, 3) * dv,
            )
        j = min(max(bisect.bisect_right(vs, v) - 1, 0), last - 1)
        hv = vs[j + 1] - vs[j]
        tv = min((v - vs[j]) / hv, 1.0)
        out = [
            hermite(tv, hv, row(j)[c], row(j + 1)[c], slope(j, c), slope(j + 1, c))[0]
            for c in range(4)
        ]
        return out[0], out[1], out[2], out[3]


def suter_grid(
    min_step: float = 2e-3, growth: float = 0.1, max_step: float = math.pi / 90.0
) -> tuple[float, ...]:
    """A grid of x over [0, 2 pi], finest at the lines of zero flow x = 0, pi, 2 pi [rad].

    At small openings the characteristic changes over a flow angle of the order of the opening
    near q = 0: the step grows from ``min_step`` there by ``growth`` times the distance from
    the line, up to ``max_step``; the grid is symmetric about x = pi/2, pi and 3 pi/2, which
    it contains, as it contains the rated point's x = 5 pi/4 (and its mirror images), so that
    a table is exact there.
    """
    half = [0.0]
    while half[-1] < 0.5 * math.pi:
        half.append(half[-1] + min(max_step, min_step + growth * half[-1]))
    scale = 0.5 * math.pi / half[-1]
    half = [g * scale for g in half[:-1]] + [0.5 * math.pi]
    points = {0.0, math.pi, 2.0 * math.pi}
    quarter = RATED_X - math.pi
    near = min(half, key=lambda g: abs(g - quarter))
    half = [quarter if g == near else g for g in half]
    for g in half:
        points.update((g, math.pi - g, math.pi + g, 2.0 * math.pi - g))
    return tuple(sorted(points))


def tabulate(
    head_torque: Callable[[float, float, float], tuple[float, float]],
    openings: Sequence[float],
    grid: Sequence[float] | None = None,
    source: str = "<table>",
) -> SuterTable:
    """The Suter table of a turbine given as per-unit (h, m) = head_torque(q, n, Y), on the
    unit circle q = sin(x - pi), n = cos(x - pi) where WH = h and WB = m.

    Exact for a turbine that obeys the affinity laws; for another (the paper's surface cluster)
    it is the characteristic at q^2 + n^2 = 1 extended by similarity.
    """
    xs = tuple(grid) if grid is not None else suter_grid()
    wh, wb = [], []
    for y in openings:
        rows = [head_torque(math.sin(x - math.pi), math.cos(x - math.pi), y) for x in xs]
        h = [r[0] for r in rows]
        m = [r[1] for r in rows]
        h[-1], m[-1] = h[0], m[0]  # x = 0 and 2 pi: the same point, to the last bit
        wh.append(tuple(h))
        wb.append(tuple(m))
    return SuterTable(tuple(float(y) for y in openings), xs, tuple(wh), tuple(wb), source)


def tabulate_rated_head(
    steady: Callable[[float, float, float], tuple[float, float]],
    openings: Sequence[float],
    grid: Sequence[float] | None = None,
    source: str = "<table>",
    largest_speed: float = 20.0,
) -> SuterTable:
    """The Suter table of a turbine known in the first quadrant by its steady characteristic
    (Q, M) = steady(X, Y, H) (per-unit): on each ray x of the first quadrant (q, n >= 0) the
    point at rated head H = 1, where WH = 1/(q^2 + n^2) and WB = M/(q^2 + n^2); the rest of
    the circle, where such a turbine is not defined, linear in x between the quadrant's ends.

    This is the characteristic at rated head extended by the affinity laws: exact for a
    turbine that obeys them, for the surface cluster of Eq. 3 the unit quantities n11, Q11,
    M11 of its rated-head section. A ray that meets H = 1 only beyond ``largest_speed`` is
    filled too.
    """
    from scipy.optimize import brentq

    xs = tuple(grid) if grid is not None else suter_grid()
    quadrant = [i for i, x in enumerate(xs) if math.pi <= x <= 1.5 * math.pi]
    wh_rows, wb_rows = [], []
    for y in openings:
        wh: list[float | None] = [None] * len(xs)
        wb: list[float | None] = [None] * len(xs)
        for i in quadrant:
            s, c = math.sin(xs[i] - math.pi), math.cos(xs[i] - math.pi)

            def gap(r: float, s: float = s, c: float = c, y: float = y) -> float:
                return r * s - steady(r * c, y, 1.0)[0]

            top = largest_speed / max(c, 1e-12) if c > 0.0 else largest_speed
            if not gap(1e-9) * gap(top) < 0.0:
                continue
            r = brentq(gap, 1e-9, top, xtol=1e-15, rtol=1e-15)
            wh[i] = 1.0 / (r * r)
            wb[i] = steady(r * c, y, 1.0)[1] / (r * r)
        known = [i for i in range(len(xs)) if wh[i] is not None]
        if not known:
            raise ValueError(f"the turbine has no point at rated head at opening {y}")
        for values in (wh, wb):
            _fill_periodic(xs, values, known)
        wh[-1], wb[-1] = wh[0], wb[0]
        wh_rows.append(tuple(float(v) for v in wh))  # type: ignore[arg-type]
        wb_rows.append(tuple(float(v) for v in wb))  # type: ignore[arg-type]
    return SuterTable(tuple(float(y) for y in openings), xs, tuple(wh_rows), tuple(wb_rows), source)


def _fill_periodic(xs: Sequence[float], values: list[float | None], known: list[int]) -> None:
    """Fill the unknown entries of ``values`` linearly in x between the known ones, across the
    seam x = 0 = 2 pi (the last point is the first)."""
    period = 2.0 * math.pi
    first, last = known[0], known[-1]
    for i in range(len(xs)):
        if values[i] is not None:
            continue
        left = max((k for k in known if k < i), default=None)
        right = min((k for k in known if k > i), default=None)
        xl = xs[left] if left is not None else xs[last] - period
        xr = xs[right] if right is not None else xs[first] + period
        vl = values[left if left is not None else last]
        vr = values[right if right is not None else first]
        assert vl is not None and vr is not None
        values[i] = vl + (vr - vl) * (xs[i] - xl) / (xr - xl)
