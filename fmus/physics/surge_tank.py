"""Headrace tunnel and surge tank upstream of the penstock (simple or throttled tank).

reservoir --- tunnel (rigid water column, friction) --- surge tank --- penstock (MOC) --- turbine

Levels and heads are in m above the tailwater (the datum of the net head), flows in m^3/s.

Notes
-----
Tunnel, a rigid water column of length L_t and area A_t between the reservoir level Z_r and the
head H_j at the tank's junction (Chaudhry 2014, Eq. 11.1)::

    (L_t/(g A_t)) dQ_t/dt = Z_r - H_j - k_t Q_t |Q_t|,   k_t = f_t L_t/(2 g D_t A_t^2)

Tank of area A_s and level z, fed by Q_s = Q_t - Q_p (Q_p: penstock inflow), with a throttle
(orifice) of loss coefficient k_s at its entrance (k_s = 0: simple tank)::

    A_s dz/dt = Q_s,   H_j = z + k_s Q_s |Q_s|

The penstock's C- characteristic closes the junction: H_j = C_M + B Q_p (in a plant's
:mod:`.waterway` the manifold's outflow, the sum of the penstock flows, closes it instead).
One step of dt (the MOC step) integrates both equations by the trapezoidal rule, with the
tunnel friction linearised about the old flow (|Q_t| Q_t'); the junction then reduces to one
monotone equation k_s x|x| + c x = d for the new tank flow x, solved in closed form. The
trapezoidal rule conserves the energy of the frictionless mass oscillation, whose period for a
small amplitude is (Chaudhry 2014, Eq. 11.9)::

    T = 2 pi sqrt(L_t A_s/(g A_t))

A level above the overflow level z_max, or below the tunnel crown z_min (the tank drains and air
enters the tunnel), ends the model's range: :func:`check_tank_level` raises
:class:`SurgeTankLevelError` naming the time and the level, never a silent negative depth.

References
----------
M. H. Chaudhry, *Applied Hydraulic Transients*, 3rd ed., Springer, 2014, ch. 11.
D. Thoma, *Zur Theorie des Wasserschlosses bei selbsttätig geregelten Turbinenanlagen*, 1910.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from .errors import ModelRangeError
from .moc import GRAVITY


class SurgeTankLevelError(ModelRangeError):
    """The surge-tank level left the tank: overflow above z_max or drained below z_min."""


@dataclass(frozen=True)
class SurgeTankParameters:
    """Tunnel and surge tank; levels in m above the tailwater."""

    reservoir_level: float
    """Reservoir level Z_r [m]."""
    tunnel_inertance: float
    """L_t/(g A_t) [s^2/m^2]."""
    tunnel_loss: float
    """Tunnel friction coefficient k_t [s^2/m^5]: head loss k_t Q_t|Q_t| [m]."""
    tank_area: float
    """Tank cross-section A_s [m^2]."""
    throttle_loss: float
    """Throttle (orifice) loss coefficient k_s [s^2/m^5]; 0 for a simple tank."""
    level_min: float
    """Lowest admissible level z_min [m]: the tunnel crown at the tank."""
    level_max: float
    """Highest admissible level z_max [m]: the overflow (top of the tank)."""


class TunnelAndTank(Protocol):
    """Parameters of a headrace tunnel and surge tank (those of the elastic penstock's upstream
    end and of a plant's Waterway): lengths [m], areas [m^2], levels [m above the tailwater]."""

    @property
    def L_t(self) -> float: ...
    @property
    def tunnel_area(self) -> float: ...
    @property
    def g(self) -> float: ...
    @property
    def tunnel_loss(self) -> float: ...
    @property
    def reservoir_level(self) -> float: ...
    @property
    def A_s(self) -> float: ...
    @property
    def k_s(self) -> float: ...
    @property
    def z_min(self) -> float: ...
    @property
    def z_max(self) -> float: ...


def tank_parameters(p: TunnelAndTank) -> SurgeTankParameters:
    """The tunnel and tank of ``p`` as :class:`SurgeTankParameters`."""
    return SurgeTankParameters(
        reservoir_level=p.reservoir_level,
        tunnel_inertance=tunnel_inertance(p.L_t, p.tunnel_area, p.g),
        tunnel_loss=p.tunnel_loss,
        tank_area=p.A_s,
        throttle_loss=p.k_s,
        level_min=p.z_min,
        level_max=p.z_max,
    )


@dataclass(frozen=True)
class SurgeTankState:
    """State of tunnel and tank at one time level."""

    tunnel_flow: float
    """Tunnel flow Q_t [m^3/s] (towards the tank)."""
    level: float
    """Tank level z [m]."""
    tank_flow: float
    """Flow into the tank Q_s = Q_t - Q_p [m^3/s]."""
    junction_head: float
    """Head H_j at the junction of tunnel, tank and penstock [m]."""


def tunnel_inertance(length: float, area: float, g: float = GRAVITY) -> float:
    """Inertance L_t/(g A_t) of the tunnel's water column [s^2/m^2]."""
    return length / (g * area)


def mass_oscillation_period(
    tunnel_length: float, tunnel_area: float, tank_area: float, g: float = GRAVITY
) -> float:
    """Small-amplitude period T = 2 pi sqrt(L_t A_s/(g A_t)) of the tunnel-tank oscillation [s]."""
    return 2.0 * math.pi * math.sqrt(tunnel_length * tank_area / (g * tunnel_area))


def thoma_area(
    tunnel_length: float,
    tunnel_area: float,
    tunnel_loss: float,
    net_head: float,
    g: float = GRAVITY,
) -> float:
    """Thoma's least stable tank area A_th = L_t/(2 g k_t A_t H) [m^2] (Chaudhry 2014, §11.7):
    a governed unit needs A_s > A_th for the mass oscillation to decay.

    Parameters
    ----------
    tunnel_length, tunnel_area : L_t [m], A_t [m^2]
    tunnel_loss : k_t [s^2/m^5], head loss k_t Q^2 [m]
    net_head : net head H of the unit [m]
    """
    return tunnel_length / (2.0 * g * tunnel_loss * tunnel_area * net_head)


def steady_tank_state(params: SurgeTankParameters, flow: float) -> SurgeTankState:
    """Steady state at the turbine flow ``flow``: Q_t = Q, no tank flow, level Z_r - k_t Q^2."""
    level = params.reservoir_level - params.tunnel_loss * flow * abs(flow)
    return SurgeTankState(flow, level, 0.0, level)


def _signed_quadratic_root(k: float, c: float, d: float) -> float:
    """The root x of k x|x| + c x = d (k >= 0, c > 0): unique, as the left side increases."""
    return 2.0 * d / (c + math.sqrt(c * c + 4.0 * k * abs(d)))


def junction_head(level: float, tank_flow: float, params: SurgeTankParameters) -> float:
    """Head H_j = z + k_s Q_s|Q_s| at the tank's junction [m] (k_s = 0: the level)."""
    return level + params.throttle_loss * tank_flow * abs(tank_flow)


def tunnel_tank_derivatives(
    tunnel_flow: float, level: float, outflow: float, params: SurgeTankParameters
) -> tuple[float, float]:
    """(dQ_t/dt [m^3/s^2], dz/dt [m/s]) of the rigid tunnel and the tank feeding the outflow
    Q_out [m^3/s] of a plant's manifold (the ODE form of the module's equations, used by the
    :mod:`.waterway` block and the monolithic plant; Q_s = Q_t - Q_out)."""
    tank_flow = tunnel_flow - outflow
    head = junction_head(level, tank_flow, params)
    loss = params.tunnel_loss * tunnel_flow * abs(tunnel_flow)
    return (params.reservoir_level - head - loss) / params.tunnel_inertance, (
        tank_flow / params.tank_area
    )


def tank_step(
    state: SurgeTankState, b0: float, b1: float, dt: float, params: SurgeTankParameters
) -> tuple[float, float, float]:
    """The tank and its throttle over one step ``dt`` (trapezoidal rule) at a junction whose
    net inflow at the new time level is linear in the junction head, Q_s' = b0 - b1 H_j'
    (b1 > 0: the tunnel's and the outflow's relations; dt = 0: the junction now).

    Returns (Q_s' [m^3/s], H_j' [m], z' [m]): H_j' = z' + k_s Q_s'|Q_s'| with
    z' = z + dt (Q_s + Q_s')/(2 A_s), solved in closed form for Q_s'.
    """
    beta = 0.5 * dt / params.tank_area
    # H_j' = z + beta (Q_s + Q_s') + k_s Q_s'|Q_s'| with H_j' = (b0 - Q_s')/b1
    tank_flow = _signed_quadratic_root(
        params.throttle_loss,
        beta + 1.0 / b1,
        b0 / b1 - state.level - beta * state.tank_flow,
    )
    head = (b0 - tank_flow) / b1
    level = state.level + beta * (state.tank_flow + tank_flow)
    return tank_flow, head, level


def tank_junction_step(
    state: SurgeTankState, c_minus: float, B: float, dt: float, params: SurgeTankParameters
) -> tuple[SurgeTankState, float]:
    """Tunnel, tank and the penstock's upstream node advanced by one step ``dt``.

    Parameters
    ----------
    state : tunnel and tank at the old time level
    c_minus : C_M arriving at the penstock's upstream node [m]
    B : the penstock's characteristic impedance [s/m^2]
    dt : time step [s] (the MOC step)
    params : tunnel and tank

    Returns
    -------
    (new state, penstock inflow Q_p [m^3/s]); the penstock node's head is the new
    ``junction_head``. The level is not checked here (:func:`check_tank_level`).
    """
    alpha = 0.5 * dt / params.tunnel_inertance
    lin = 1.0 + alpha * params.tunnel_loss * abs(state.tunnel_flow)
    old_rhs = (
        params.reservoir_level
        - state.junction_head
        - params.tunnel_loss * state.tunnel_flow * abs(state.tunnel_flow)
    )
    # Q_t' = a0 - a1 H_j'
    a0 = (state.tunnel_flow + alpha * (old_rhs + params.reservoir_level)) / lin
    a1 = alpha / lin
    # Q_s' = Q_t' - (H_j' - C_M)/B = b0 - b1 H_j'
    tank_flow, head, level = tank_step(state, a0 + c_minus / B, a1 + 1.0 / B, dt, params)
    tunnel_flow = a0 - a1 * head
    inflow = (head - c_minus) / B
    return SurgeTankState(tunnel_flow, level, tank_flow, head), inflow


def check_tank_level(level: float, time: float, params: SurgeTankParameters) -> None:
    """Raise :class:`SurgeTankLevelError` if the level is outside [z_min, z_max].

    Parameters
    ----------
    level : tank level z [m]
    time : time of that level [s], named in the message
    params : the tank, with its limits
    """
    if level > params.level_max:
        raise SurgeTankLevelError(
            f"surge tank overflows at t = {time:.6g} s: level z = {level:.4f} m above the "
            f"overflow level z_max = {params.level_max:g} m"
        )
    if not level >= params.level_min:  # also NaN
        raise SurgeTankLevelError(
            f"surge tank drains at t = {time:.6g} s: level z = {level:.4f} m below the tunnel "
            f"crown z_min = {params.level_min:g} m (air would enter the tunnel)"
        )
