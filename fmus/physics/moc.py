"""Elastic penstock by the method of characteristics (MOC), with its boundary conditions.

The penstock of the paper is a rigid water column (Eq. 4, :mod:`.penstock`). Here the water is
compressible and the pipe walls elastic: pressure waves travel at the wave speed a, and the
head rise of a closure near the reflection time 2L/a is the Joukowsky rise, not T_w dq/dt.

Variables are SI: piezometric head H [m] (above the tailwater, the datum of the net head) and
discharge Q [m^3/s] at the nodes i = 0 ... N of N equal reaches of length dx = L/N.

Notes
-----
Water-hammer equations of a horizontal pipe of area A, diameter D, Darcy friction factor f
(Wylie & Streeter 1993, Eq. 3-1/3-2; Chaudhry 2014, §3.2)::

    dH/dt + a^2/(g A) dQ/dx = 0
    dQ/dt + g A dH/dx + f Q|Q| / (2 D A) = 0

Along the characteristics dx/dt = +a (C+) and dx/dt = -a (C-) they become ordinary differential
equations. With the Courant number a dt/dx = 1 the characteristics through a node at the new
time level start exactly at the neighbouring nodes, so no interpolation is needed and the
frictionless wave propagation is exact::

    C+:  H_P = C_P - B Q_P,   C_P = H_A + B Q_A - R Q_A |Q_A|     (A: node i-1)
    C-:  H_P = C_M + B Q_P,   C_M = H_B - B Q_B + R Q_B |Q_B|     (B: node i+1)

with the characteristic impedance B = a/(g A) [s/m^2] and the reach resistance
R = f dx/(2 g D A^2) [s^2/m^5]. An interior node is H_P = (C_P + C_M)/2,
Q_P = (C_P - C_M)/(2B); a boundary node combines one characteristic with its own relation.

Friction is steady Darcy-Weisbach, integrated to first order at the foot of the characteristic
(Wylie & Streeter §3-3). No unsteady-friction model (neither Brunone nor Zielke) is used: it
damps the later wave trains, not the first rise that decides a guarantee.

Consistency with the rigid column: the water starting time T_w = L Q_r/(g A H_r) is the same
in both models; for a -> infinity with T_w fixed the wave travel time L/a -> 0 and the MOC tends
to T_w dq/dt = -h (tested).

References
----------
E. B. Wylie, V. L. Streeter, *Fluid Transients in Systems*, Prentice Hall, 1993, ch. 3.
M. H. Chaudhry, *Applied Hydraulic Transients*, 3rd ed., Springer, 2014, ch. 3.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from . import turbine
from .errors import ModelRangeError
from .formulation import Formulation, rated_value, to_per_unit

#: Acceleration of gravity g [m/s^2].
GRAVITY = 9.81

Array = np.ndarray


def water_starting_time(
    length: float, area: float, rated_flow: float, rated_head: float, g: float = GRAVITY
) -> float:
    """Water starting (flow inertia) time T_w = L Q_r/(g A H_r) [s] (paper Eq. 4).

    Parameters
    ----------
    length : pipe length L [m]
    area : pipe cross-section A [m^2]
    rated_flow : rated discharge Q_r [m^3/s]
    rated_head : rated net head H_r [m]
    g : acceleration of gravity [m/s^2]
    """
    return length * rated_flow / (g * area * rated_head)


def area_for_water_starting_time(
    length: float, rated_flow: float, rated_head: float, T_w: float, g: float = GRAVITY
) -> float:
    """Pipe cross-section A = L Q_r/(g H_r T_w) [m^2] that gives the water starting time T_w.

    The elastic penstock takes T_w from the same catalogue entry as the rigid one and derives
    its area from it, so the two models share T_w by construction.
    """
    return length * rated_flow / (g * rated_head * T_w)


def area_diameter(area: float) -> float:
    """Diameter D = sqrt(4 A/pi) of a circular pipe of cross-section A [m]."""
    return math.sqrt(4.0 * area / math.pi)


def wave_travel_time(length: float, wave_speed: float) -> float:
    """One-way wave travel time T_e = L/a [s]; the reflection time is 2 T_e."""
    return length / wave_speed


def characteristic_impedance(wave_speed: float, area: float, g: float = GRAVITY) -> float:
    """Characteristic impedance B = a/(g A) [s/m^2]: the head change per unit flow change of a
    wave (Joukowsky, dH = -B dQ on C+)."""
    return wave_speed / (g * area)


def friction_coefficient(
    friction_factor: float, length: float, diameter: float, area: float, g: float = GRAVITY
) -> float:
    """Darcy-Weisbach loss coefficient k = f L/(2 g D A^2) [s^2/m^5]: head loss k Q|Q| [m].

    For one MOC reach (length dx) this is the reach resistance R of the characteristics.
    """
    return friction_factor * length / (2.0 * g * diameter * area * area)


def moc_time_step(length: float, wave_speed: float, reaches: int) -> float:
    """MOC time step dt = dx/a = L/(N a) [s] (Courant number 1)."""
    return length / (reaches * wave_speed)


def courant_number(wave_speed: float, time_step: float, reach_length: float) -> float:
    """Courant number a dt/dx [-]; the MOC here needs exactly 1."""
    return wave_speed * time_step / reach_length


def check_grid(length: float, wave_speed: float, reaches: float, time_step: float = 0.0) -> float:
    """The MOC time step of a grid, after checking it; ``ValueError`` with one line otherwise.

    Parameters
    ----------
    length : pipe length L [m] > 0
    wave_speed : a [m/s] > 0
    reaches : number of reaches N, a whole number >= 1
    time_step : requested internal step [s]; 0 derives it as L/(N a). A step given must give
        the Courant number a dt N/L = 1 (to 1e-6).
    """
    if not (length > 0.0 and math.isfinite(length)):
        raise ValueError(f"penstock length L_p must be > 0 m, got {length}")
    if not (wave_speed > 0.0 and math.isfinite(wave_speed)):
        raise ValueError(f"wave speed a_p must be > 0 m/s, got {wave_speed}")
    if not (reaches >= 1 and float(reaches).is_integer()):
        raise ValueError(f"number of reaches N_p must be a whole number >= 1, got {reaches}")
    dt = moc_time_step(length, wave_speed, int(reaches))
    if time_step:
        cr = courant_number(wave_speed, time_step, length / reaches)
        if not abs(cr - 1.0) <= 1e-6:
            raise ValueError(
                f"Courant number a_p*moc_step*N_p/L_p = {cr:.6g} must be 1 (the MOC does not "
                f"interpolate): expected moc_step = L_p/(N_p*a_p) = {dt:.6g} s, or 0 to derive it"
            )
    return dt


def steady_state(
    reaches: int, upstream_head: float, flow: float, resistance: float
) -> tuple[Array, Array]:
    """Steady node heads and flows (H [m], Q [m^3/s]) of a pipe of ``reaches`` reaches.

    The head drops by R Q|Q| per reach, which is exactly the MOC's own steady state (so a
    steady start stays steady to round-off).
    """
    i = np.arange(reaches + 1, dtype=float)
    H = upstream_head - i * resistance * flow * abs(flow)
    return H, np.full(reaches + 1, float(flow))


def characteristics(H: Array, Q: Array, B: float, R: float) -> tuple[Array, Array]:
    """C+ and C- values of the next time level.

    Returns ``cp`` with cp[j] = C_P of node j+1 (from node j), j = 0 ... N-1, and ``cm`` with
    cm[j] = C_M of node j (from node j+1) [m].
    """
    Qa, Qb = Q[:-1], Q[1:]
    cp = H[:-1] + B * Qa - R * Qa * np.abs(Qa)
    cm = H[1:] - B * Qb + R * Qb * np.abs(Qb)
    return cp, cm


def interior_nodes(cp: Array, cm: Array, B: float) -> tuple[Array, Array]:
    """Heads and flows of the interior nodes 1 ... N-1 from the two characteristics."""
    cp_i, cm_i = cp[:-1], cm[1:]
    return 0.5 * (cp_i + cm_i), (cp_i - cm_i) / (2.0 * B)


def reservoir_boundary(c_minus: float, B: float, reservoir_head: float) -> tuple[float, float]:
    """Upstream reservoir of constant level: H = H_res, Q = (H_res - C_M)/B [m, m^3/s]."""
    return reservoir_head, (reservoir_head - c_minus) / B


def flow_boundary(c_plus: float, B: float, flow: float) -> tuple[float, float]:
    """Downstream node of prescribed flow Q (Q = 0: a dead end, the instantly closed valve):
    H = C_P - B Q [m, m^3/s]."""
    return c_plus - B * flow, flow


def valve_boundary(
    c_plus: float, B: float, downstream_head: float, loss: float
) -> tuple[float, float]:
    """Downstream valve of head loss ``loss`` Q|Q| into a constant head H_d [m, m^3/s].

    Solves C_P - B Q - H_d = k Q|Q| (k = ``loss`` [s^2/m^5], infinite: closed) in the form
    Q = 2 d/(B + sqrt(B^2 + 4 k |d|)), d = C_P - H_d, which holds for either flow direction
    and stays exact as k -> 0 and k -> infinity. A valve discharging to the atmosphere has
    H_d = its outlet level and k = dH_0/(tau Q_0)^2 (:func:`orifice_loss`).
    """
    d = c_plus - downstream_head
    q = 0.0 if math.isinf(loss) else 2.0 * d / (B + math.sqrt(B * B + 4.0 * loss * abs(d)))
    return c_plus - B * q, q


def orifice_loss(relative_opening: float, rated_flow: float, rated_drop: float) -> float:
    """Loss coefficient k = dH_0/(tau Q_0)^2 [s^2/m^5] of a valve with relative opening tau,
    Q = tau Q_0 sqrt(dH/dH_0) (Chaudhry 2014, Eq. 3.40); infinite when closed."""
    if relative_opening <= 0.0:
        return math.inf
    return rated_drop / (relative_opening * rated_flow) ** 2


def turbine_boundary(
    runner: turbine.SurfaceCluster,
    c_plus: float,
    B: float,
    speed: float,
    opening: float,
    rated_head: float,
    rated_flow: float,
    formulation: Formulation,
) -> tuple[float, float]:
    """Downstream turbine node: the C+ characteristic with the surface-cluster turbine.

    The turbine's flow is linear in its head (repaired Eq. 3, :func:`turbine.turbine_flow`):
    Q/Q_r = q_0 + e_qh (H/H_r - 1), with q_0 the per-unit flow at rated head. With
    H = C_P - B Q this gives the closed form

        Q/Q_r = (q_0 + e_qh (C_P/H_r - 1)) / (1 + e_qh Z),   Z = B Q_r/H_r,

    where Z = T_w/T_e is the per-unit impedance of the penstock.

    Parameters
    ----------
    runner : the turbine's coefficients of Eq. 2
    c_plus : C_P arriving at the turbine [m]
    B : characteristic impedance [s/m^2]
    speed, opening : turbine speed x (X) and guide-vane opening y (Y) [pu]
    rated_head, rated_flow : H_r [m] and Q_r [m^3/s]
    formulation : ``deviation`` or ``per-unit`` (of speed and opening)

    Returns
    -------
    (H [m], Q [m^3/s]) at the turbine.

    Raises :class:`ModelRangeError` where e_qh <= 0, as :func:`turbine.turbine_head` does.
    """
    e = turbine.head_flow_coefficient(runner, opening)
    if e <= 0.0:
        raise ModelRangeError(
            f"flow-head coefficient e_qh = {runner.e_qh0:g} + {runner.e_qh1:g} y = {e:.4g} <= 0 "
            f"at opening y = {opening:.6g}: the turbine's flow-head relation (Eq. 3) is singular"
        )
    rated = rated_value(formulation)
    q0 = to_per_unit(turbine.turbine_flow(runner, rated, speed, opening, formulation), formulation)
    Z = B * rated_flow / rated_head
    q = (q0 + e * (c_plus / rated_head - 1.0)) / (1.0 + e * Z)
    Q = rated_flow * q
    return c_plus - B * Q, Q


def moc_step(
    H: Array,
    Q: Array,
    B: float,
    R: float,
    upstream: Callable[[float], tuple[float, float]],
    downstream: Callable[[float], tuple[float, float]],
) -> tuple[Array, Array, float]:
    """Advance the pipe by one time step dt = dx/a.

    Parameters
    ----------
    H, Q : node heads [m] and flows [m^3/s] at the old time level (N + 1 nodes)
    B, R : characteristic impedance [s/m^2] and reach resistance [s^2/m^5]
    upstream : (H, Q) of node 0 from its C- value, e.g.
        ``lambda cm: reservoir_boundary(cm, B, H_res)``
    downstream : (H, Q) of node N from its C+ value, e.g.
        ``lambda cp: valve_boundary(cp, B, H_d, k)``

    Returns
    -------
    (H', Q', C_P of node N) at the new time level.
    """
    cp, cm = characteristics(H, Q, B, R)
    Hn, Qn = np.empty_like(H), np.empty_like(Q)
    Hn[1:-1], Qn[1:-1] = interior_nodes(cp, cm, B)
    Hn[0], Qn[0] = upstream(float(cm[0]))
    c_plus = float(cp[-1])
    Hn[-1], Qn[-1] = downstream(c_plus)
    return Hn, Qn, c_plus
