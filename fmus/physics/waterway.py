"""The shared waterway of a plant of several units: headrace tunnel, surge tank and a manifold
with N outlets, one penstock per unit (docs/plant.md).

reservoir --- tunnel (rigid, or elastic by MOC) --- surge tank --- manifold --- N penstocks

Levels and heads are in m above the tailwater, flows in m^3/s inside; the block exchanges
per-unit values with the units: its inputs are the penstock flows q_k (Q_k) of the units in
the formulation's values, its output the per-unit manifold head H_m/H_r that each unit's
penstock takes as its inlet head (:func:`.penstock.flow_derivative`,
:meth:`.elastic.ElasticPenstockTurbineModel.upstream_level`).

Notes
-----
The manifold draws the outflow Q_out = sum_k Q_r Q_k (per-unit Q_k; Q_r (1 + q_k) in the
deviation formulation) of the first ``outlets`` inputs. With a surge tank the junction of
tunnel, tank and manifold has the tank's equations of :mod:`.surge_tank`:
Q_s = Q_t - Q_out, A_s dz/dt = Q_s, H_m = z + k_s Q_s|Q_s|.

* **Rigid tunnel** (the default): the tunnel is a rigid water column,
  (L_t/(g A_t)) dQ_t/dt = Z_r - H_m - k_t Q_t|Q_t| (:func:`.surge_tank.tunnel_tank_derivatives`),
  integrated with the outflow held over a communication step by RK4 with equal substeps of
  at most ``substep`` (as the rigid penstock). A rigid tunnel needs the tank: without it the
  tunnel and the penstocks are one water column whose flows are tied algebraically, so the
  combination is refused.
* **Elastic tunnel**: the tunnel by the method of characteristics (:mod:`.moc`, wave speed a_t,
  N_t reaches, Courant number 1, step L_t/(N_t a_t)) from the reservoir to the junction, whose
  C+ characteristic closes the junction: with the tank, H_m and Q_s from
  :func:`.surge_tank.tank_step`; without it, H_m = C_P - B_t Q_out.

The reservoir level is the level that makes the rated point (every unit at Q_r, the manifold
at H_r) steady: Z_r = H_r + k_t (N Q_r)^2. The manifold's rated head H_r is the datum of the
per-unit inlet head of the units (1 at the rated point), so the rated point is steady for rigid
and elastic penstocks alike; the absolute levels are those of penstocks without loss at rated
flow.

Causality: the tank level and the rigid tunnel's flow are states; the manifold head depends
directly on the outflow where the throttle acts (k_s > 0) or the tunnel is elastic. The units'
penstock flows are states (rigid column) or the inlet node's flow at the last MOC level
(elastic penstock), so the waterway and the units form no algebraic loop.

References
----------
M. H. Chaudhry, *Applied Hydraulic Transients*, 3rd ed., Springer, 2014, ch. 11 (surge tanks,
multiple units on one tunnel).
E. B. Wylie, V. L. Streeter, *Fluid Transients in Systems*, Prentice Hall, 1993, ch. 3, 4.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import moc, surge_tank
from .errors import ModelRangeError, check_non_negative, check_positive
from .formulation import DEVIATION, Formulation, check_formulation, to_per_unit
from .integrators import rk4_integrate
from .surge_tank import SurgeTankParameters, SurgeTankState

#: Catalogue parameters of the Waterway block, in value-reference order: the rated head and
#: flow of a unit, tunnel and tank (shared with ``ElasticPenstockTurbine``) and the elastic
#: tunnel's wave speed and reaches.
PARAMETER_NAMES = ("H_r", "Q_r", "L_t", "D_t", "f_t", "A_s", "k_s", "z_max", "z_min", "a_t", "N_t")

#: The most outlets (units) of one Waterway: its FMUs have this many flow inputs.
MAX_OUTLETS = 8


def flow_input_names(n: int = MAX_OUTLETS) -> list[str]:
    """The Waterway's flow inputs ``flow_1`` ... ``flow_n``, one per outlet."""
    return [f"flow_{k}" for k in range(1, n + 1)]


def manifold_outflow(
    flows: Sequence[float], rated_flow: float, outlets: int, formulation: Formulation
) -> float:
    """Outflow of the manifold Q_out = sum over the outlets of Q_r Q_k [m^3/s].

    Parameters
    ----------
    flows : the units' penstock flows q_k (deviation) or Q_k (per-unit) [pu], in outlet order
    rated_flow : rated flow of a unit Q_r [m^3/s]
    outlets : number of outlets N (the first N flows count)
    formulation : ``deviation`` or ``per-unit``
    """
    total = 0.0
    for k in range(outlets):
        total += rated_flow * to_per_unit(flows[k], formulation)
    return total


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise ValueError(message)


@dataclass(frozen=True)
class WaterwayParameters:
    """Tunnel, tank and manifold; :meth:`check` validates them (one-line ``ValueError``)."""

    H_r: float
    """Rated net head of a unit [m]: the manifold's rated head, datum of the per-unit head."""
    Q_r: float
    """Rated discharge of a unit [m^3/s]."""
    L_t: float
    """Tunnel length [m]."""
    D_t: float
    """Tunnel diameter [m]."""
    f_t: float
    """Darcy-Weisbach friction factor of the tunnel [-]."""
    A_s: float
    """Surge tank area [m^2]."""
    k_s: float
    """Throttle loss coefficient of the tank entrance [s^2/m^5]; 0: simple tank."""
    z_max: float
    """Overflow level of the tank [m above the tailwater]."""
    z_min: float
    """Tunnel crown at the tank: lowest admissible level [m above the tailwater]."""
    a_t: float
    """Wave speed of the tunnel [m/s] (elastic tunnel)."""
    N_t: int
    """Number of MOC reaches of the tunnel [-] (elastic tunnel)."""
    outlets: int = 1
    """Number of outlets N (units on the manifold), 1 ... :data:`MAX_OUTLETS`."""
    surge_tank: bool = True
    """A surge tank at the junction (True) or none (needs the elastic tunnel)."""
    elastic_tunnel: bool = False
    """Tunnel by the method of characteristics (True) or a rigid water column (False)."""
    g: float = moc.GRAVITY
    """Acceleration of gravity [m/s^2]."""

    @classmethod
    def from_mapping(
        cls,
        values: Mapping[str, float],
        outlets: float = 1,
        surge_tank: bool = True,
        elastic_tunnel: bool = False,
    ) -> WaterwayParameters:
        """From catalogue values (:data:`PARAMETER_NAMES`) and the block's own parameters,
        checked."""
        n = float(values["N_t"])
        _check(
            n >= 1 and n.is_integer(), f"number of reaches N_t must be a whole number >= 1, got {n}"
        )
        count = float(outlets)
        _check(
            1 <= count <= MAX_OUTLETS and count.is_integer(),
            f"outlets must be a whole number in [1, {MAX_OUTLETS}], got {outlets}",
        )
        p = cls(
            N_t=int(n),
            outlets=int(count),
            surge_tank=bool(surge_tank),
            elastic_tunnel=bool(elastic_tunnel),
            **{k: float(values[k]) for k in PARAMETER_NAMES if k != "N_t"},
        )
        p.check()
        return p

    @property
    def tunnel_area(self) -> float:
        """Tunnel area A_t [m^2]."""
        return math.pi * self.D_t**2 / 4.0

    @property
    def reach_resistance(self) -> float:
        """Resistance R_t = f_t dx/(2 g D_t A_t^2) of one MOC reach of the tunnel [s^2/m^5]."""
        dx = self.L_t / self.N_t
        return moc.friction_coefficient(self.f_t, dx, self.D_t, self.tunnel_area, self.g)

    @property
    def tunnel_loss(self) -> float:
        """Tunnel friction coefficient k_t [s^2/m^5]: head loss k_t Q_t|Q_t| (the elastic
        tunnel's: N_t R_t, its own steady loss)."""
        if self.elastic_tunnel:
            return self.N_t * self.reach_resistance
        return moc.friction_coefficient(self.f_t, self.L_t, self.D_t, self.tunnel_area, self.g)

    @property
    def rated_outflow(self) -> float:
        """Outflow N Q_r of the manifold at the rated point [m^3/s]."""
        return self.outlets * self.Q_r

    @property
    def reservoir_level(self) -> float:
        """Reservoir level that makes the rated point steady: H_r + k_t (N Q_r)^2 [m]."""
        return self.H_r + self.tunnel_loss * self.rated_outflow**2

    @property
    def time_step(self) -> float:
        """MOC step of the elastic tunnel L_t/(N_t a_t) [s] (Courant number 1)."""
        return moc.moc_time_step(self.L_t, self.a_t, self.N_t)

    @property
    def impedance(self) -> float:
        """Characteristic impedance of the tunnel B_t = a_t/(g A_t) [s/m^2]."""
        return moc.characteristic_impedance(self.a_t, self.tunnel_area, self.g)

    def tank(self) -> SurgeTankParameters:
        """Tunnel and tank as :class:`~.surge_tank.SurgeTankParameters`."""
        return surge_tank.tank_parameters(self)

    def check(self) -> None:
        """Raise ``ValueError`` naming the first parameter out of its range."""
        check_positive("rated head H_r", self.H_r, "m")
        check_positive("rated flow Q_r", self.Q_r, "m^3/s")
        check_positive("tunnel length L_t", self.L_t, "m")
        check_positive("tunnel diameter D_t", self.D_t, "m")
        check_non_negative("tunnel friction factor f_t", self.f_t, "")
        if self.elastic_tunnel:
            check_positive("tunnel wave speed a_t", self.a_t, "m/s")
        if not self.surge_tank:
            _check(
                self.elastic_tunnel,
                "a rigid tunnel needs the surge tank: without it the tunnel and the penstocks "
                "are one water column (set surge_tank = true or elastic_tunnel = true)",
            )
            return
        check_positive("surge tank area A_s", self.A_s, "m^2")
        check_non_negative("throttle loss k_s", self.k_s, "s^2/m^5")
        _check(
            self.z_min < self.H_r < self.z_max,
            f"the rated tank level {self.H_r:.4g} m must lie between the tunnel crown "
            f"z_min = {self.z_min:g} m and the overflow level z_max = {self.z_max:g} m",
        )


@dataclass(frozen=True)
class WaterwayOutputs:
    """The block's outputs at one time."""

    manifold_head: float
    """Per-unit manifold head H_m/H_r [pu], the units' inlet head."""
    tank_level: float
    """Surge tank level z [m] (the manifold head without a tank)."""
    tunnel_flow: float
    """Flow Q_t at the tunnel's downstream end [m^3/s]."""
    tank_flow: float
    """Flow into the tank Q_s = Q_t - Q_out [m^3/s]."""
    outflow: float
    """Outflow Q_out of the manifold, the sum of the penstock flows [m^3/s]."""


class WaterwayModel:
    """The Waterway block: tunnel, tank and manifold (see the module notes).

    State, rigid tunnel: (Q_t, z). Elastic tunnel: node heads and flows of the tunnel at the
    last MOC level t_k (its last node the junction), the C+ value that reached the junction
    there, and the tank. Inputs: the per-unit flows of the outlets. Outputs:
    :class:`WaterwayOutputs`.
    """

    def __init__(
        self,
        params: WaterwayParameters,
        formulation: Formulation = DEVIATION,
        start_time: float = 0.0,
    ):
        params.check()
        self.params = params
        self.formulation = check_formulation(formulation)
        self.tank_params = params.tank()
        self.start_time = float(start_time)
        self.time = self.start_time
        """Current time (the master's) [s]."""
        q = params.rated_outflow
        steady = surge_tank.steady_tank_state(self.tank_params, q)
        self.tank: SurgeTankState = steady
        """Tunnel flow, tank level, tank flow and junction head (at the last MOC level with
        the elastic tunnel)."""
        if params.elastic_tunnel:
            self.dt = params.time_step
            self.B = params.impedance
            self.R = params.reach_resistance
            self.level_index = 0
            """Index k of the last MOC level of the tunnel, at t_k = start_time + k dt."""
            self.H, self.Q = moc.steady_state(
                params.N_t, self.tank_params.reservoir_level, q, self.R
            )
            self.c_plus = float(self.H[-1] + self.B * self.Q[-1])
            """C+ value that reached the junction at t_k [m]."""

    @property
    def level_time(self) -> float:
        """Time t_k of the elastic tunnel's last MOC level [s]."""
        return self.start_time + self.level_index * self.dt

    def outflow(self, flows: Sequence[float]) -> float:
        """Outflow Q_out = sum of Q_r Q_k over the outlets [m^3/s] for the per-unit (or
        deviation) flows ``flows`` of the units."""
        return manifold_outflow(flows, self.params.Q_r, self.params.outlets, self.formulation)

    def _junction_now(self, outflow: float) -> SurgeTankState:
        """The elastic tunnel's junction at the current time for the outflow given."""
        p = self.params
        c_plus = moc.incoming_c_plus(
            self.c_plus, self.H, self.Q, self.B, self.R, self.time, self.level_time, self.dt
        )
        if not p.surge_tank:
            head, flow = moc.flow_boundary(c_plus, self.B, outflow)
            return SurgeTankState(flow, head, 0.0, head)
        a0, a1 = c_plus / self.B, 1.0 / self.B
        tank_flow, head, level = surge_tank.tank_step(
            self.tank, a0 - outflow, a1, 0.0, self.tank_params
        )
        return SurgeTankState(a0 - a1 * head, level, tank_flow, head)

    def outputs(self, flows: Sequence[float]) -> WaterwayOutputs:
        """The outputs now for the per-unit flows ``flows`` of the outlets."""
        outflow = self.outflow(flows)
        if self.params.elastic_tunnel:
            now = self._junction_now(outflow)
            head, level, tunnel, tank = now.junction_head, now.level, now.tunnel_flow, now.tank_flow
        else:
            tunnel, level = self.tank.tunnel_flow, self.tank.level
            tank = tunnel - outflow
            head = surge_tank.junction_head(level, tank, self.tank_params)
        return WaterwayOutputs(head / self.params.H_r, level, tunnel, tank, outflow)

    def _advance_level(self, outflow: float) -> None:
        """One MOC step of the elastic tunnel from t_k to t_k + dt, the outflow held."""
        p, B = self.params, self.B
        new_tank = self.tank

        def junction(c_plus: float) -> tuple[float, float]:
            nonlocal new_tank
            if not p.surge_tank:
                return moc.flow_boundary(c_plus, B, outflow)
            a0, a1 = c_plus / B, 1.0 / B
            tank_flow, head, level = surge_tank.tank_step(
                self.tank, a0 - outflow, a1, self.dt, self.tank_params
            )
            new_tank = SurgeTankState(a0 - a1 * head, level, tank_flow, head)
            return head, new_tank.tunnel_flow

        reservoir = self.tank_params.reservoir_level
        H, Q, c_plus = moc.moc_step(
            self.H, self.Q, B, self.R, lambda cm: moc.reservoir_boundary(cm, B, reservoir), junction
        )
        t_new = self.level_time + self.dt
        if not (np.all(np.isfinite(H)) and np.all(np.isfinite(Q))):
            raise ModelRangeError(f"non-finite head or flow in the tunnel at t = {t_new:.6g} s")
        if p.surge_tank:
            surge_tank.check_tank_level(new_tank.level, t_new, self.tank_params)
        else:
            new_tank = SurgeTankState(float(Q[-1]), float(H[-1]), 0.0, float(H[-1]))
        self.H, self.Q, self.c_plus, self.tank = H, Q, c_plus, new_tank
        self.level_index += 1

    def step(self, flows: Sequence[float], dt: float, substep: float) -> None:
        """Advance to ``time + dt`` with the flows held (``substep``: the rigid tunnel's
        largest RK4 substep [s]; the elastic tunnel advances by its MOC step)."""
        outflow = self.outflow(flows)
        t_end = self.time + dt
        if self.params.elastic_tunnel:
            levels = moc.levels_due(t_end, self.start_time, self.dt)
            while self.level_index < levels:
                self._advance_level(outflow)
            self.time = t_end
            return
        tp = self.tank_params
        tunnel, level = rk4_integrate(
            lambda _t, s: surge_tank.tunnel_tank_derivatives(s[0], s[1], outflow, tp),
            0.0,
            [self.tank.tunnel_flow, self.tank.level],
            dt,
            substep,
        )
        if not (math.isfinite(tunnel) and math.isfinite(level)):
            raise ModelRangeError(f"non-finite tunnel flow or tank level at t = {t_end:.6g} s")
        surge_tank.check_tank_level(level, t_end, tp)
        tank = tunnel - outflow
        self.tank = SurgeTankState(tunnel, level, tank, surge_tank.junction_head(level, tank, tp))
        self.time = t_end
