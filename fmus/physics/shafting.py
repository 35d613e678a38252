"""Rotor shafting: Lagrangian coupling of rotation and lateral motion with the speed equation
(paper Eq. 21-27; docs/model.md, Lagrangian to Physical mapping).

Generalised coordinates: the generator-rotor centre (x1, y1) [m] and the rotation angle theta
[rad]. The runner centre is (x2, y2) = (x1, y1) + r (cos theta, sin theta), with
r = d - l sin a (Fig. 2).
With M_s = m1 + m2 + m_f and U_e = m1 e1 + m2 (e2 + r), Lagrange's equations are

    M_s x1'' - U_e sin(theta) theta'' = R_x
    M_s y1'' + U_e cos(theta) theta'' = R_y
    J_eff theta'' - U_e sin(theta) x1'' + U_e cos(theta) y1'' + C = tau

R_x = F_x + U_e w^2 cos(theta) - (k1 + k2) x1 - k2 r cos(theta) (and R_y alike), C = k2 r (-x1 sin
theta + y1 cos theta), tau = M_gB (m_t - m_g - e_n x). The speed state is x (deviation) or X
(per-unit), w = omega_r (1 + x) or omega_r X, and theta'' = omega_r dx/dt with
J_eff = T_ab M_gB/omega_r, so the rotational equation is the paper's speed equation (Eq. 8)
T_ab dx/dt = m_t - m_g - e_n x - tau_r/M_gB, plus the small lateral reaction torque tau_r.

The state vector is (speed, theta, x1, y1, dx1/dt, dy1/dt).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

from . import shaft_forces as sf
from .formulation import DEVIATION, Formulation, check_formulation


@dataclass(frozen=True)
class ShaftingParameters:
    """Parameters of the Shafting block (units as in ``parameters.toml``)."""

    T_ab: float
    e_n: float
    M_gB: float
    omega_r: float
    k1: float
    k2: float
    m1: float
    m2: float
    e1: float
    e2: float
    c: float
    k_r: float
    f: float
    delta: float
    k_j: float
    I_j: float
    mu0: float
    delta0: float
    R: float
    L: float
    mu: float
    h_oil: float
    R_b: float
    L_b: float
    K_h: float
    B0: float
    C_y: float
    C_x: float
    alpha_b: float
    k_w: float
    xi: float
    K0: float
    D0: float
    m_f: float
    tau0: float
    n_seal: float
    b_seal: float
    c_s: float
    d: float
    l: float  # noqa: E741 - the paper's symbol for the turbine shaft length
    a: float

    @classmethod
    def from_mapping(cls, values: Mapping[str, float]) -> ShaftingParameters:
        """Build from a name -> value mapping (extra names are ignored)."""
        return cls(**{f.name: float(values[f.name]) for f in fields(cls)})

    @property
    def misalignment_radius(self) -> float:
        """r = d - l sin(a) [m], runner-centre offset from the rotor centre (Fig. 2)."""
        return self.d - self.l * math.sin(math.radians(self.a))

    @property
    def lateral_mass(self) -> float:
        """M_s = m1 + m2 + m_f [kg] (seal fluid mass moved into the mass, Eq. 20)."""
        return self.m1 + self.m2 + self.m_f

    @property
    def unbalance(self) -> float:
        """U_e = m1 e1 + m2 (e2 + r) [kg m], the rotating unbalance (docs/model.md, Repairs G9)."""
        return self.m1 * self.e1 + self.m2 * (self.e2 + self.misalignment_radius)

    @property
    def rotational_inertia(self) -> float:
        """J_eff = T_ab M_gB / omega_r [kg m^2], consistent with the speed equation (G11)."""
        return self.T_ab * self.M_gB / self.omega_r


class ShaftingModel:
    """Right-hand side of the Shafting block with the parameter-derived constants precomputed.

    Plain floats and ``math`` only: this is the inner loop of the pythonfmu Shafting FMU. It is
    the readable reference of the equations; the native FMUs run the same operations in C
    (``fmus/native/c/hc_shaft.c``, held to these methods by ``tests/test_native_kernel.py``).
    """

    def __init__(self, params: ShaftingParameters, formulation: Formulation = DEVIATION):
        self.params = params
        self.formulation = check_formulation(formulation)
        p = params
        self.r = p.misalignment_radius
        self.Ms = p.lateral_mass
        self.Ue = p.unbalance
        self.J = p.rotational_inertia
        self.J_reduced = self.J - self.Ue * self.Ue / self.Ms
        self.k12 = p.k1 + p.k2
        self.k2r = p.k2 * self.r
        self.sigma_per_omega = sf.oil_film_sommerfeld(1.0, p.mu, p.R_b, p.L_b, p.h_oil)
        self.blade_unit = sf.blade_force(1.0, p.B0, p.C_y, p.C_x, p.alpha_b)
        self.speed_offset = 1.0 if self.formulation == DEVIATION else 0.0
        # each force's parameters as one tuple: the inner loop looks them up once, not per call
        self._rub = (p.k_r, p.f, p.delta)
        self._ump = (p.R, p.L, p.k_j, p.I_j, p.mu0, p.delta0)
        self._pulsation = (p.k_w, p.xi)
        self._seal = (p.K0, p.D0, p.m_f, p.tau0, p.n_seal, p.b_seal, p.c_s)

    # -- kinematics -------------------------------------------------------------------------
    def omega(self, speed: float) -> float:
        """Shaft angular speed w = omega_r (1 + x) or omega_r X [rad/s]."""
        return self.params.omega_r * (speed + self.speed_offset)

    def speed_deviation(self, speed: float) -> float:
        """x = X - 1 in per-unit, x itself in deviation."""
        return speed + self.speed_offset - 1.0

    def runner_position(self, theta: float, x1: float, y1: float) -> tuple[float, float]:
        """Runner centre (x2, y2) = (x1 + r cos theta, y1 + r sin theta) [m]."""
        return x1 + self.r * math.cos(theta), y1 + self.r * math.sin(theta)

    # -- forces -----------------------------------------------------------------------------
    def external_force(
        self,
        theta: float,
        omega: float,
        x: float,
        y: float,
        vx: float,
        vy: float,
        flow_pu: float,
        head_pu: float,
    ) -> tuple[float, float]:
        """Sum of the external forces of Eq. 22 on the rotor node [N] (docs/model.md, Shaft
        forces)."""
        fx, fy = sf.damping_force(vx, vy, self.params.c)
        gx, gy = sf.rub_force(x, y, *self._rub)  # k_r, f, delta
        fx += gx
        fy += gy
        gx, gy = sf.ump_force(x, y, *self._ump)  # R, L, k_j, I_j, mu0, delta0
        fx += gx
        fy += gy
        gx, gy = sf.oil_film_force(x, y, vx, vy, self.sigma_per_omega * omega)
        fx += gx
        fy += gy
        gx, gy = sf.hydraulic_imbalance_force(theta, flow_pu, self.params.K_h)
        fx += gx
        fy += gy
        q2 = flow_pu * flow_pu
        fx += self.blade_unit[0] * q2
        fy += self.blade_unit[1] * q2
        gx, gy = sf.pressure_pulsation_force(x, y, theta, head_pu, *self._pulsation)  # k_w, xi
        fx += gx
        fy += gy
        # K0, D0, m_f, tau0, n_seal, b_seal, c_s
        gx, gy = sf.seal_force(x, y, vx, vy, omega, head_pu, *self._seal)
        return fx + gx, fy + gy

    def driving_torque(self, speed: float, torque: float, load_torque: float) -> float:
        """tau = M_gB (m_t - m_g - e_n x) [N m] (Eq. 5/23; per-unit: M - M_g - e_n (X - 1))."""
        p = self.params
        return p.M_gB * (torque - load_torque - p.e_n * self.speed_deviation(speed))

    # -- equations of motion ----------------------------------------------------------------
    def lateral_forces(
        self,
        theta: float,
        omega: float,
        x: float,
        y: float,
        vx: float,
        vy: float,
        flow_pu: float,
        head_pu: float,
    ) -> tuple[float, float]:
        """(R_x, R_y) of the lateral Lagrange equations [N] (docs/model.md, Equations of motion):
        external forces, the unbalance U_e w^2 and the bearing and misalignment stiffness forces."""
        fx, fy = self.external_force(theta, omega, x, y, vx, vy, flow_pu, head_pu)
        ct, st = math.cos(theta), math.sin(theta)
        ue_w2 = self.Ue * omega * omega
        return (
            fx + ue_w2 * ct - self.k12 * x - self.k2r * ct,
            fy + ue_w2 * st - self.k12 * y - self.k2r * st,
        )

    def accelerations(
        self,
        state: Sequence[float],
        torque: float,
        load_torque: float,
        flow_pu: float,
        head_pu: float,
    ) -> tuple[float, float, float]:
        """(theta'', x1'', y1'') from the 3x3 Lagrange system in closed form (docs/model.md,
        Equations of motion).

        Raises :class:`~.shaft_forces.ShaftModelRangeError` outside the force models' range.
        """
        speed, theta, x, y, vx, vy = state
        w = self.omega(speed)
        rx, ry = self.lateral_forces(theta, w, x, y, vx, vy, flow_pu, head_pu)
        ct, st = math.cos(theta), math.sin(theta)
        cc = self.k2r * (-x * st + y * ct)
        tau = self.driving_torque(speed, torque, load_torque)
        thdd = (tau - cc + self.Ue * (rx * st - ry * ct) / self.Ms) / self.J_reduced
        xdd, ydd = self.lateral_accelerations(rx, ry, thdd, ct, st)
        return thdd, xdd, ydd

    def lateral_accelerations(
        self, rx: float, ry: float, theta_ddot: float, cos_theta: float, sin_theta: float
    ) -> tuple[float, float]:
        """(x1'', y1'') [m/s^2] of the lateral Lagrange equations M_s x1'' - U_e sin(theta)
        theta'' = R_x, M_s y1'' + U_e cos(theta) theta'' = R_y for a given theta'' [rad/s^2]
        (docs/model.md, Equations of motion); (R_x, R_y) from :meth:`lateral_forces`."""
        return (
            (rx + self.Ue * theta_ddot * sin_theta) / self.Ms,
            (ry - self.Ue * theta_ddot * cos_theta) / self.Ms,
        )

    def derivatives(
        self,
        state: Sequence[float],
        torque: float,
        load_torque: float,
        flow_pu: float,
        head_pu: float,
    ) -> list[float]:
        """d/dt of (speed, theta, x1, y1, dx1/dt, dy1/dt)."""
        thdd, xdd, ydd = self.accelerations(state, torque, load_torque, flow_pu, head_pu)
        return [thdd / self.params.omega_r, self.omega(state[0]), state[4], state[5], xdd, ydd]

    def check_state(self, state: Sequence[float]) -> None:
        """Raise where ``state`` lies outside the force models' range (the conditions of
        :meth:`external_force`: air gap, seal clearance, oil-film limit) or is not finite.

        An explicit integrator never evaluates the end of its step, so a step can end past a
        singularity that none of its stages reached.
        """
        names = ("speed", "theta", "x1", "y1", "dx1/dt", "dy1/dt")
        bad = [n for n, v in zip(names, state, strict=True) if not math.isfinite(v)]
        if bad:
            raise ArithmeticError(f"{', '.join(bad)} not finite")
        p = self.params
        x, y = state[2], state[3]
        r1 = math.hypot(x, y)
        sf.ump_stiffness(r1, p.R, p.L, p.k_j, p.I_j, p.mu0, p.delta0)  # air gap
        sf.seal_coefficients(r1, 1.0, p.K0, p.D0, p.tau0, p.n_seal, p.b_seal, p.c_s)  # seal
        sf.oil_film_force(x, y, state[4], state[5], 0.0)  # oil film

    def reaction_torque(self, state: Sequence[float], xdd: float, ydd: float) -> float:
        """Lateral reaction on the rotation tau_r = -U_e sin(theta) x1'' + U_e cos(theta) y1'' + C
        [N m]."""
        _, theta, x, y, _, _ = state
        ct, st = math.cos(theta), math.sin(theta)
        return self.Ue * (-st * xdd + ct * ydd) + self.k2r * (-x * st + y * ct)

    # -- outputs ----------------------------------------------------------------------------
    def runner_outputs(self, state: Sequence[float]) -> tuple[float, float, float, float]:
        """The Shafting outputs of the state alone: the runner centre x2, y2 and the radial
        displacements r1 = |(x1, y1)|, r2 = |(x2, y2)| [m]."""
        x2, y2 = self.runner_position(state[1], state[2], state[3])
        return x2, y2, math.hypot(state[2], state[3]), math.hypot(x2, y2)

    def acceleration_outputs(
        self, state: Sequence[float], thdd: float, xdd: float, ydd: float
    ) -> tuple[float, float]:
        """The Shafting outputs of the accelerations (:meth:`accelerations`): the angular
        acceleration theta''/omega_r [pu/s] (dx/dt, dX/dt) and the reaction torque
        tau_r/M_gB [pu] (:meth:`reaction_torque`)."""
        p = self.params
        return thdd / p.omega_r, self.reaction_torque(state, xdd, ydd) / p.M_gB

    def energy(self, state: Sequence[float]) -> float:
        """Mechanical energy T + U of the shaft [J] (docs/model.md, Lagrangian); conserved when all
        external forces and the driving torque vanish."""
        speed, theta, x, y, vx, vy = state
        w = self.omega(speed)
        x2, y2 = self.runner_position(theta, x, y)
        kinetic = (
            0.5 * self.Ms * (vx * vx + vy * vy)
            + self.Ue * w * (-vx * math.sin(theta) + vy * math.cos(theta))
            + 0.5 * self.J * w * w
        )
        p = self.params
        potential = 0.5 * p.k1 * (x * x + y * y) + 0.5 * p.k2 * (x2 * x2 + y2 * y2)
        return kinetic + potential
