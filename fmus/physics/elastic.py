"""Block A with an elastic waterway: MOC penstock (optionally behind a tunnel and surge tank)
and the surface-cluster turbine, with the rigid block's interface (docs/model.md, Blocks).

:class:`ElasticPenstockTurbineModel` has the inputs, outputs and methods of
:class:`~hydrocosim.fmus.physics.blocks.PenstockTurbineModel`: inputs speed x (X) and opening
y (Y), outputs torque, flow and head (deviation or per-unit), the region-switch offset D of the
same :class:`~hydrocosim.fmus.physics.blocks.TorqueRegionState`. The turbine is the same set of
functions (:mod:`.turbine`) at the penstock's downstream node (:func:`.moc.turbine_boundary`).

Plant geometry (SI, levels above the tailwater): penstock length L_p, wave speed a_p, Darcy
factor f_p, N_p reaches; rated net head H_r and flow Q_r. The penstock area is not a parameter
of its own: it follows from the water starting time T_w of the rigid model,
A = L_p Q_r/(g H_r T_w) (:func:`.moc.area_for_water_starting_time`), so both models have the same
T_w and the elastic one tends to the rigid one as a_p grows. The reservoir level is the level
that makes the rated point (H = H_r at Q = Q_r) steady: H_r plus the friction losses at Q_r.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from . import moc, penstock, surge_tank, turbine
from .blocks import TorqueRegionState
from .errors import ModelRangeError, check_non_negative, check_positive
from .formulation import DEVIATION, Formulation
from .surge_tank import SurgeTankParameters

#: Catalogue parameters of the elastic waterway (block ``ElasticPenstockTurbine``), besides T_w.
PARAMETER_NAMES = (
    "L_p",
    "a_p",
    "f_p",
    "N_p",
    "H_r",
    "Q_r",
    "L_t",
    "D_t",
    "f_t",
    "A_s",
    "k_s",
    "z_max",
    "z_min",
)


@dataclass(frozen=True)
class ElasticPenstockParameters:
    """Geometry of the elastic waterway; :meth:`check` validates it (one-line ``ValueError``)."""

    T_w: float
    """Water starting time of the penstock [s] (the rigid model's T_w)."""
    L_p: float
    """Penstock length [m]."""
    a_p: float
    """Wave speed [m/s]."""
    f_p: float
    """Darcy-Weisbach friction factor of the penstock [-]."""
    N_p: int
    """Number of MOC reaches [-]."""
    H_r: float
    """Rated net head [m]."""
    Q_r: float
    """Rated discharge [m^3/s]."""
    surge_tank: bool = False
    """Upstream boundary: a tunnel and a surge tank (True) or a reservoir (False)."""
    L_t: float = 1.0
    """Tunnel length [m]."""
    D_t: float = 1.0
    """Tunnel diameter [m]."""
    f_t: float = 0.0
    """Darcy-Weisbach friction factor of the tunnel [-]."""
    A_s: float = 1.0
    """Surge tank area [m^2]."""
    k_s: float = 0.0
    """Throttle loss coefficient of the tank entrance [s^2/m^5]; 0: simple tank."""
    z_max: float = math.inf
    """Overflow level of the tank [m above the tailwater]."""
    z_min: float = -math.inf
    """Tunnel crown at the tank: lowest admissible level [m above the tailwater]."""
    moc_step: float = 0.0
    """Requested MOC step [s]; 0: L_p/(N_p a_p). A step given must give Courant number 1."""
    g: float = moc.GRAVITY
    """Acceleration of gravity [m/s^2]."""

    @classmethod
    def from_mapping(
        cls, values: Mapping[str, float], surge_tank: bool = False, moc_step: float = 0.0
    ) -> ElasticPenstockParameters:
        """From catalogue values (T_w and :data:`PARAMETER_NAMES`), checked."""
        n = float(values["N_p"])
        if not (n >= 1 and n.is_integer()):
            raise ValueError(f"number of reaches N_p must be a whole number >= 1, got {n}")
        p = cls(
            T_w=float(values["T_w"]),
            N_p=int(n),
            surge_tank=bool(surge_tank),
            moc_step=float(moc_step),
            **{k: float(values[k]) for k in PARAMETER_NAMES if k != "N_p"},
        )
        p.check()
        return p

    @property
    def area(self) -> float:
        """Penstock area A = L_p Q_r/(g H_r T_w) [m^2]."""
        return moc.area_for_water_starting_time(self.L_p, self.Q_r, self.H_r, self.T_w, self.g)

    @property
    def diameter(self) -> float:
        """Penstock diameter [m]."""
        return moc.area_diameter(self.area)

    @property
    def time_step(self) -> float:
        """MOC step dt = L_p/(N_p a_p) [s] (Courant number 1)."""
        return moc.check_grid(self.L_p, self.a_p, self.N_p, self.moc_step)

    @property
    def impedance(self) -> float:
        """Characteristic impedance B = a/(g A) [s/m^2]."""
        return moc.characteristic_impedance(self.a_p, self.area, self.g)

    @property
    def reach_resistance(self) -> float:
        """Reach resistance R = f dx/(2 g D A^2) [s^2/m^5]."""
        dx = self.L_p / self.N_p
        return moc.friction_coefficient(self.f_p, dx, self.diameter, self.area, self.g)

    @property
    def tunnel_area(self) -> float:
        """Tunnel area [m^2]."""
        return math.pi * self.D_t**2 / 4.0

    @property
    def tunnel_loss(self) -> float:
        """Tunnel friction coefficient k_t [s^2/m^5] (0 without a surge tank)."""
        if not self.surge_tank:
            return 0.0
        return moc.friction_coefficient(self.f_t, self.L_t, self.D_t, self.tunnel_area, self.g)

    @property
    def reservoir_level(self) -> float:
        """Reservoir level that makes the rated point steady: H_r + losses at Q_r [m]."""
        penstock_loss = self.N_p * self.reach_resistance
        return self.H_r + (penstock_loss + self.tunnel_loss) * self.Q_r**2

    def tank(self) -> SurgeTankParameters:
        """Tunnel and tank as :class:`~.surge_tank.SurgeTankParameters`."""
        return surge_tank.tank_parameters(self)

    def check(self) -> None:
        """Raise ``ValueError`` naming the first parameter out of its range."""
        check_positive("T_w", self.T_w, "s")
        check_positive("rated head H_r", self.H_r, "m")
        check_positive("rated flow Q_r", self.Q_r, "m^3/s")
        check_non_negative("friction factor f_p", self.f_p, "")
        check_non_negative("moc_step", self.moc_step, "s")
        moc.check_grid(self.L_p, self.a_p, self.N_p, self.moc_step)
        if not self.surge_tank:
            return
        check_positive("tunnel length L_t", self.L_t, "m")
        check_positive("tunnel diameter D_t", self.D_t, "m")
        check_non_negative("tunnel friction factor f_t", self.f_t, "")
        check_positive("surge tank area A_s", self.A_s, "m^2")
        check_non_negative("throttle loss k_s", self.k_s, "s^2/m^5")
        level = surge_tank.steady_tank_state(self.tank(), self.Q_r).level
        if not self.z_min < level < self.z_max:
            raise ValueError(
                f"the rated tank level {level:.4g} m must lie between the tunnel crown "
                f"z_min = {self.z_min:g} m and the overflow level z_max = {self.z_max:g} m"
            )


class ElasticPenstockTurbineModel(TorqueRegionState):
    """Block A, elastic: MOC penstock (reservoir or tunnel + surge tank upstream) and turbine.

    State: node heads and flows of the penstock at the last MOC time level t_k, the C+ value
    that reached the turbine there, the tunnel and tank state, and the discrete state D and
    region. The outputs at a time t in [t_k, t_k + dt) use the C+ value interpolated to t and
    the inputs given: they have the direct feedthrough of the rigid block's outputs (the flow
    too: a wave answers an opening change at once).
    """

    def __init__(
        self,
        params: ElasticPenstockParameters,
        runner: turbine.SurfaceCluster,
        formulation: Formulation = DEVIATION,
        start_time: float = 0.0,
    ):
        super().__init__(runner, formulation)
        params.check()
        self.params = params
        self.dt = params.time_step
        self.B = params.impedance
        self.R = params.reach_resistance
        self.start_time = float(start_time)
        self.time = self.start_time
        """Current time (the master's) [s]."""
        self.level_index = 0
        """Index k of the last MOC time level, at t_k = start_time + k dt."""
        self._tank_params = params.tank() if params.surge_tank else None
        q_r = params.Q_r
        if self._tank_params is not None:
            self.tank: surge_tank.SurgeTankState | None = surge_tank.steady_tank_state(
                self._tank_params, q_r
            )
            inlet = self.tank.junction_head
        else:
            self.tank = None
            inlet = params.reservoir_level
        self.H, self.Q = moc.steady_state(params.N_p, inlet, q_r, self.R)
        self.c_plus = float(self.H[-1] + self.B * self.Q[-1])
        """C+ value that reached the turbine at t_k [m]."""

    # -- per-unit <-> SI ---------------------------------------------------------------------
    def _relative(self, head_m: float, flow_m3s: float) -> tuple[float, float]:
        """(head, flow) in the formulation's values from SI."""
        h, q = head_m / self.params.H_r, flow_m3s / self.params.Q_r
        if self.formulation == DEVIATION:
            return h - 1.0, q - 1.0
        return h, q

    @property
    def flow(self) -> float:
        """Turbine flow q (Q) at the last MOC time level [pu]."""
        return self._relative(self.H[-1], self.Q[-1])[1]

    @property
    def tank_level(self) -> float:
        """Surge tank level z [m above the tailwater]; the reservoir level without a tank."""
        return self.tank.level if self.tank is not None else self.params.reservoir_level

    @property
    def level_time(self) -> float:
        """Time t_k of the last MOC level [s]."""
        return self.start_time + self.level_index * self.dt

    def head(self, flow: float, speed: float, opening: float) -> float:
        """Relative head h (H) of the turbine at flow q (Q): the repaired Eq. 3, as the rigid
        block (it holds at the turbine node)."""
        return turbine.turbine_head(self.runner, flow, speed, opening, self.formulation)

    def _turbine_node(self, c_plus: float, speed: float, opening: float) -> tuple[float, float]:
        p = self.params
        return moc.turbine_boundary(
            self.runner, c_plus, self.B, speed, opening, p.H_r, p.Q_r, self.formulation
        )

    def _incoming(self) -> float:
        """C+ value reaching the turbine now, interpolated between t_k and t_k + dt [m]."""
        return moc.incoming_c_plus(
            self.c_plus, self.H, self.Q, self.B, self.R, self.time, self.level_time, self.dt
        )

    def outputs(self, speed: float, opening: float) -> tuple[float, float, float]:
        """(torque, flow, head) now for the given inputs."""
        self.update_region(speed, opening)
        H, Q = self._turbine_node(self._incoming(), speed, opening)
        h, q = self._relative(H, Q)
        m = turbine.turbine_torque(self.runner, speed, opening, h, self.offset, self.formulation)
        return m, q, h

    def upstream_level(self, inlet_head: float = penstock.RESERVOIR_INLET_HEAD) -> float:
        """Head upstream of the penstock (or of the tunnel with a surge tank) [m] for the
        per-unit inlet head ``inlet_head``: the reservoir level plus (inlet_head - 1) H_r, so
        that 1 is this block's own reservoir, which makes the rated point steady."""
        return self.params.reservoir_level + (inlet_head - 1.0) * self.params.H_r

    @property
    def inlet_flow(self) -> float:
        """Flow q (Q) at the penstock inlet, node 0, at the last MOC time level [pu]: what the
        penstock draws from a plant's manifold (:mod:`.waterway`)."""
        return self._relative(self.H[0], self.Q[0])[1]

    def _advance_level(self, speed: float, opening: float, inlet_head: float) -> None:
        """One MOC step from t_k to t_k + dt with the inputs held."""
        tank_params, new_tank = self._tank_params, self.tank
        level = self.upstream_level(inlet_head)
        if tank_params is not None and level != tank_params.reservoir_level:
            tank_params = replace(tank_params, reservoir_level=level)

        def upstream(c_minus: float) -> tuple[float, float]:
            nonlocal new_tank
            if tank_params is None:
                return moc.reservoir_boundary(c_minus, self.B, level)
            assert new_tank is not None
            new_tank, inflow = surge_tank.tank_junction_step(
                new_tank, c_minus, self.B, self.dt, tank_params
            )
            return new_tank.junction_head, inflow

        H, Q, c_plus = moc.moc_step(
            self.H,
            self.Q,
            self.B,
            self.R,
            upstream,
            lambda cp: self._turbine_node(cp, speed, opening),
        )
        t_new = self.level_time + self.dt
        if not (np.all(np.isfinite(H)) and np.all(np.isfinite(Q))):
            raise ModelRangeError(f"non-finite head or flow in the penstock at t = {t_new:.6g} s")
        if tank_params is not None:
            assert new_tank is not None
            surge_tank.check_tank_level(new_tank.level, t_new, tank_params)
        self.H, self.Q, self.c_plus, self.tank = H, Q, c_plus, new_tank
        self.level_index += 1

    def step(
        self,
        speed: float,
        opening: float,
        dt: float,
        substep: float = 0.0,
        inlet_head: float = penstock.RESERVOIR_INLET_HEAD,
    ) -> None:
        """Advance to ``time + dt`` with the inputs held: every MOC level up to that time.

        ``substep`` is not used (the MOC step is L_p/(N_p a_p)); it keeps the rigid block's
        signature. A communication step need not be a multiple of the MOC step: the outputs
        in between are interpolated (:meth:`outputs`). ``inlet_head`` is the per-unit head at
        the inlet (:meth:`upstream_level`; 1: this block's reservoir).
        """
        self.update_region(speed, opening)
        t_end = self.time + dt
        levels = moc.levels_due(t_end, self.start_time, self.dt)
        while self.level_index < levels:
            self._advance_level(speed, opening, inlet_head)
        self.time = t_end
