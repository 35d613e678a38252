"""The characteristic turbine: head and torque from a complete characteristic in Suter form
(:mod:`.suter`), the rigid water column and the elastic penstock's turbine node on it
(docs/characteristic.md, The characteristic turbine).

In per-unit values of the rated point (flow q, speed n, head h, torque m, opening Y), for an
opening at or above the table's smallest Y_0, with x = pi + atan2(q, n):

    h = WH(x, Y) (q^2 + n^2),   m = WB(x, Y) (q^2 + n^2),
    dh/dq = n dWH/dx + 2 q WH          (dx/dq = n/(q^2 + n^2)).

Below Y_0 the guide vanes are taken as a nozzle: the flow through them scales with the opening
at a given head and speed, so with s = Y/Y_0 and q* = q/s,

    h = h_0(q*, n),   m = m_0(0, n) + s (m_0(q*, n) - m_0(0, n)),

from the row Y_0 (h_0, m_0), the exact small-opening limit of the Euler runner
(:mod:`.francis`: head quadratic and torque linear in c_u1 ~ Q/Y); continuous at Y_0, and at
Y -> 0 the torque tends to the zero-flow torque m_0(0, n) of the table. At Y <= 0 the vanes are
closed (and at or below :data:`CLOSED_OPENING`): no flow, the torque m_0(0, n), the head the
waterway's.

The head is a function of the flow, so the rigid column q' = (h_in - h(q))/T_w needs no
iteration; it is stiff where dh/dq is large, as the vanes close (dh/dq ~ 2 h/q ~ 1/Y), so it
is integrated by the L-stable two-stage SDIRK method of Alexander (order 2), each stage a
monotone scalar equation solved by a safeguarded Newton iteration (:func:`monotone_root`), in
substeps short beside the stiffness where the vanes close (:func:`column_substeps`).
At the elastic penstock's turbine node the C+ characteristic H = C_P - B Q meets the
turbine: c_P/H_r - Z q - h(q) = 0, Z = B Q_r/H_r, solved by the same iteration.

References
----------
R. Alexander, "Diagonally implicit Runge-Kutta methods for stiff O.D.E.'s", SIAM J. Numer.
Anal. 14(6), 1006-1021, 1977; E. Hairer, G. Wanner, *Solving Ordinary Differential Equations
II*, 2nd ed., Springer, 1996, §IV.6.
M. H. Chaudhry, *Applied Hydraulic Transients*, 3rd ed., Springer, 2014, §7 (turbine boundary
with Suter characteristics).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .errors import ModelRangeError
from .integrators import substeps
from .suter import SuterTable

#: gamma = 1 - 1/sqrt(2) of Alexander's two-stage SDIRK method (L-stable, order 2).
SDIRK_GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
#: Relative tolerance of the Newton iteration on the flow [-].
ROOT_TOLERANCE = 1e-13
#: Most iterations of the Newton iteration (and of the bracket search).
ROOT_ITERATIONS = 100
#: Largest h lambda of a column substep, lambda = (dh/dq)/T_w its stiffness [-].
STIFF_STEP = 1.0
#: Most substeps of one step of the column.
MAX_COLUMN_SUBSTEPS = 1000
#: Openings at or below this are closed [pu]: the torque through vanes open by less grows as
#: q^2/Y for the flow the water column still carries, and an opening a master extrapolated to
#: zero in floating point (1e-19) would give a torque of 1e11 for one step.
CLOSED_OPENING = 1e-9


def is_closed(opening: float) -> bool:
    """The vanes are closed: an opening at or below :data:`CLOSED_OPENING` (or NaN-free
    comparison: a NaN opening is not closed)."""
    return opening <= CLOSED_OPENING


def suter_angle(q: float, n: float) -> float:
    """x = pi + atan2(q, n) in [0, 2 pi] [rad] (x = 0 and 2 pi: q = +-0 at n < 0)."""
    return math.pi + math.atan2(q, n)


def _row_head(table: SuterTable, q: float, n: float, opening: float) -> tuple[float, float]:
    """(h, dh/dq) from the interpolated table at an opening >= Y_0."""
    wh, _, dwh, _ = table.values(suter_angle(q, n), opening)
    return wh * (q * q + n * n), n * dwh + 2.0 * q * wh


def _row_torque(table: SuterTable, q: float, n: float, opening: float) -> float:
    """m from the interpolated table at an opening >= Y_0."""
    return table.values(suter_angle(q, n), opening)[1] * (q * q + n * n)


def head_and_slope(table: SuterTable, q: float, n: float, opening: float) -> tuple[float, float]:
    """Per-unit head h and its flow derivative dh/dq at flow q, speed n, opening Y > 0.

    Parameters
    ----------
    table : the characteristic
    q, n : per-unit flow and speed [pu]
    opening : guide-vane opening Y > 0 [pu] (below the table's Y_0: the nozzle law)
    """
    y0 = table.openings[0]
    if opening >= y0:
        return _row_head(table, q, n, opening)
    s = opening / y0
    h, slope = _row_head(table, q / s, n, y0)
    return h, slope / s


def characteristic_head(table: SuterTable, q: float, n: float, opening: float) -> float:
    """Per-unit head h at flow q, speed n, opening Y > 0 [pu]."""
    return head_and_slope(table, q, n, opening)[0]


def zero_flow_torque(table: SuterTable, n: float) -> float:
    """The torque m_0(0, n) at zero flow of the smallest opening: the zero-opening torque [pu]
    (disc friction and the runner's churning in the closed casing)."""
    return _row_torque(table, 0.0, n, table.openings[0])


def characteristic_torque(table: SuterTable, q: float, n: float, opening: float) -> float:
    """Per-unit torque m at flow q, speed n, opening Y (closed, :func:`is_closed`: the zero-flow
    torque) [pu]."""
    y0 = table.openings[0]
    if opening >= y0:
        return _row_torque(table, q, n, opening)
    m0 = zero_flow_torque(table, n)
    if is_closed(opening):
        return m0
    s = opening / y0
    return m0 + s * (_row_torque(table, q / s, n, y0) - m0)


def monotone_root(f: Callable[[float], tuple[float, float]], guess: float, what: str) -> float:
    """The root of an increasing function f (f(x) returns (value, derivative)) by Newton's
    iteration from ``guess``, safeguarded: every point evaluated bounds the root from one side,
    and a Newton step that would leave the bounds (or has no positive slope) is replaced by a
    bisection of the bounds, or, with one side still open, by a step towards it doubling from
    max(1, |guess|)/8. It ends where the step is below ROOT_TOLERANCE (1 + |x|). Raises
    :class:`ModelRangeError` naming ``what`` if it does not converge.
    """
    x = guess
    value, slope = f(x)
    lo, hi = -math.inf, math.inf
    step = 0.125 * max(1.0, abs(guess))
    for _ in range(ROOT_ITERATIONS):
        if value == 0.0:
            return x
        if value < 0.0:
            lo = x
        else:
            hi = x
        nxt = x - value / slope if slope > 0.0 else math.nan
        if abs(nxt - x) <= ROOT_TOLERANCE * (1.0 + abs(x)):
            return nxt
        if not lo < nxt < hi:
            if lo > -math.inf and hi < math.inf:
                nxt = 0.5 * (lo + hi)
            else:
                nxt = x - step if value > 0.0 else x + step
                step *= 2.0
        if abs(nxt - x) <= ROOT_TOLERANCE * (1.0 + abs(x)):
            return nxt
        x = nxt
        value, slope = f(x)
    raise ModelRangeError(f"the {what} did not converge near {x:.6g}")


def column_step(
    table: SuterTable, q: float, n: float, opening: float, inlet_head: float, T_w: float, h: float
) -> float:
    """One SDIRK step of size h of the rigid column q' = (h_in - h(q))/T_w (per-unit) [pu].

    Stages Q_i = q + h (a_i1 k_1 + a_i2 k_2), k_i = f(Q_i), with a_11 = a_22 = gamma,
    a_21 = 1 - gamma (stiffly accurate: the new flow is Q_2). Each stage solves
    G(Q) = Q - c - gamma h f(Q) = 0, increasing in Q where h(q) is (a turbine). With the vanes
    closed (Y <= 0) the flow is 0.
    """
    if is_closed(opening):
        return 0.0
    gh = SDIRK_GAMMA * h

    def stage(c: float) -> float:
        def g(Q: float) -> tuple[float, float]:
            head, slope = head_and_slope(table, Q, n, opening)
            return Q - c - gh * (inlet_head - head) / T_w, 1.0 + gh * slope / T_w

        return monotone_root(g, c, "flow of the rigid column")

    q1 = stage(q)
    k1 = (q1 - q) / gh
    return stage(q + (1.0 - SDIRK_GAMMA) * h * k1)


def column_substeps(
    dt: float, substep: float, table: SuterTable, q: float, n: float, opening: float, T_w: float
) -> tuple[int, float]:
    """Number and size of the column's substeps over ``dt``: at most ``substep``, and small
    enough that h lambda <= :data:`STIFF_STEP` with the stiffness lambda = (dh/dq)/T_w at the
    start (the closing vanes: lambda ~ 1/Y), where the SDIRK stages would overshoot the
    equilibrium; at most :data:`MAX_COLUMN_SUBSTEPS`."""
    count, h = substeps(dt, substep)
    if is_closed(opening) or count == 0:
        return count, h
    stiffness = head_and_slope(table, q, n, opening)[1] / T_w
    if stiffness * h > STIFF_STEP:
        ratio = dt * stiffness / STIFF_STEP
        count = math.ceil(ratio) if ratio < MAX_COLUMN_SUBSTEPS else MAX_COLUMN_SUBSTEPS
        h = dt / count
    return count, h


def turbine_node(
    table: SuterTable,
    c_plus: float,
    B: float,
    n: float,
    opening: float,
    H_r: float,
    Q_r: float,
    guess: float,
) -> tuple[float, float]:
    """(H [m], Q [m^3/s]) at the elastic penstock's turbine node from the C+ value C_P [m].

    Solves c_P/H_r - Z q - h(q) = 0 (Z = B Q_r/H_r, the per-unit impedance), decreasing in q,
    from the per-unit ``guess`` (the last flow); closed vanes: Q = 0, H = C_P.
    """
    if is_closed(opening):
        return c_plus, 0.0
    Z = B * Q_r / H_r
    cp = c_plus / H_r

    def g(q: float) -> tuple[float, float]:
        head, slope = head_and_slope(table, q, n, opening)
        return Z * q + head - cp, Z + slope

    q = monotone_root(g, guess, "flow at the turbine node")
    Q = Q_r * q
    return c_plus - B * Q, Q
