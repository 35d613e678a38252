"""A Francis runner from its design data: the Euler turbine equation with velocity triangles,
shock (incidence) and outlet-swirl losses, wall friction and disc friction, defined in all four
quadrants (docs/characteristic.md, The Francis runner model).

The model follows the mechanistic turbine model of OpenHPL (its ``Francis``: the Euler shaft
power over the inlet and outlet velocity triangles, a shock loss in the incidence at the runner
inlet, a loss in the outlet whirl and a wall friction ~ Q^2; Vytvytskyi & Lie) and the Euler
turbine equation in the form of Nielsen (2015) and Brekke. It extends it past the turbine
quadrant: for reverse flow the velocity triangles change ends (the water enters the runner at
the outlet without swirl and leaves the inlet along the blades), and the two triangles are
blended over a narrow band of the flow angle, so that head and torque are smooth through zero
flow, zero speed and both signs of each.

Velocity triangles (radii r1, r2; inlet height b1; areas A1 = 2 pi r1 b1, A2 = pi r2^2;
peripheral speeds u = omega r; meridional speeds c_m = Q/A; blade angles beta measured from the
peripheral direction, the relative velocity along a blade having w_u = -c_m cot(beta); guide
vane angle alpha1 with sin(alpha1) = Y sin(alpha1_r)):

* turbine flow (Q > 0): c_u1 = c_m1 cot(alpha1) (the guide vanes), c_u2 = u2 - c_m2 cot(beta2)
  (the blades at the outlet); losses: the shock (c_u1 - u1 + c_m1 cot(beta1))^2/2 of the
  relative velocity's mismatch with the inlet blade, and the outlet whirl c_u2^2/2;
* reverse flow (Q < 0): c_u2 = 0 (the draft tube), c_u1 = u1 - c_m1 cot(beta1) (the blades);
  losses: the shock (c_m2 cot(beta2) - u2)^2/2 at the outlet blade edge and the mismatch
  (c_u1 - c_m1 cot(alpha1))^2/2 with the guide vanes.

Euler: torque T = rho Q (r1 c_u1 - r2 c_u2), specific work e = u1 c_u1 - u2 c_u2; energy:
g H = e + losses (turbine) or e - losses (reverse: the losses are dissipated either way). Both
give the forced-vortex head g H = (u1^2 - u2^2)/2 at Q = 0, where the torque is the disc
friction -k_d omega|omega| alone. Every term is homogeneous of degree 2 in (Q, omega), so the
runner obeys the affinity laws exactly and its complete characteristic is a Suter table
(:mod:`.suter`).

References
----------
T. K. Nielsen, "Simulation model for Francis and Reversible Pump Turbines", Int. J. Fluid
Machinery and Systems 8(3), 169-182, 2015.
H. Brekke, *Pumper & Turbiner*, NTNU, 2003 (the Euler turbine equation, velocity triangles).
OpenHPL (OpenSimHub/OpenHPL), ``ElectroMech/Turbines/Francis.mo``; L. Vytvytskyi, B. Lie,
"Mechanistic model for Francis turbines in OpenModelica", IFAC-PapersOnLine 51(2), 2018.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Density of water rho [kg/m^3].
WATER_DENSITY = 1000.0
#: Acceleration of gravity g [m/s^2] (that of the elastic waterway, moc.GRAVITY).
GRAVITY = 9.81


@dataclass(frozen=True)
class FrancisRunner:
    """Design data of a Francis runner and its rated point (SI, angles in degrees)."""

    r1: float
    """Runner inlet radius r1 [m]."""
    b1: float
    """Runner inlet height b1 [m]."""
    r2: float
    """Runner outlet radius r2 [m]; outlet area pi r2^2."""
    beta1: float
    """Inlet blade angle beta1 [deg], from the peripheral direction."""
    beta2: float
    """Outlet blade angle beta2 [deg], from the peripheral direction."""
    alpha1_r: float
    """Guide-vane flow angle alpha1 at rated opening Y = 1 [deg]."""
    k_f: float
    """Wall friction: a loss k_f Q|Q| of specific energy [1/m^4]."""
    k_d: float
    """Disc friction: a torque -k_d omega|omega| [N m s^2]."""
    blend: float
    """Width of the blend of the turbine and reverse velocity triangles in the flow angle,
    sin(theta) = q/sqrt(q^2 + n^2) [-]."""
    H_r: float
    """Rated net head H_r [m]."""
    Q_r: float
    """Rated discharge Q_r [m^3/s]."""
    omega_r: float
    """Rated angular speed omega_r [rad/s]."""
    M_r: float
    """Rated shaft torque M_r [N m] (the torque base M_gB of the unit)."""

    @property
    def inlet_area(self) -> float:
        """A1 = 2 pi r1 b1 [m^2]."""
        return 2.0 * math.pi * self.r1 * self.b1

    @property
    def outlet_area(self) -> float:
        """A2 = pi r2^2 [m^2]."""
        return math.pi * self.r2 * self.r2

    @property
    def max_opening(self) -> float:
        """The opening Y = 1/sin(alpha1_r) at which the guide vanes stand radial [pu]."""
        return 1.0 / math.sin(math.radians(self.alpha1_r))


def guide_vane_cotangent(opening: float, alpha1_r: float) -> float:
    """cot(alpha1) of the guide-vane flow angle at opening Y, sin(alpha1) = Y sin(alpha1_r).

    The throat between two vanes is proportional to sin(alpha1) at a fixed vane pitch, and the
    opening Y is the throat relative to the rated one.

    Parameters
    ----------
    opening : guide-vane opening Y, 0 < Y <= 1/sin(alpha1_r) [pu]
    alpha1_r : flow angle at Y = 1 [deg]
    """
    s = opening * math.sin(math.radians(alpha1_r))
    if not 0.0 < s <= 1.0:
        top = 1.0 / math.sin(math.radians(alpha1_r))
        raise ValueError(
            f"guide-vane opening Y = {opening:.6g} outside (0, {top:.6g}] of the runner "
            "(sin(alpha1) = Y sin(alpha1_r) must lie in (0, 1])"
        )
    return math.sqrt(1.0 - s * s) / s


def flow_direction_weight(q: float, n: float, blend: float) -> float:
    """Weight s of the turbine triangles (1 - s: the reverse ones), s = (1 + tanh(sin(theta)/
    blend))/2 with sin(theta) = q/sqrt(q^2 + n^2) of the per-unit flow q and speed n [-].

    A function of the flow angle alone keeps the runner homogeneous in (q, n); s = 1/2 at
    q = n = 0, where every velocity is zero.
    """
    r = math.hypot(q, n)
    if r == 0.0:
        return 0.5
    return 0.5 * (1.0 + math.tanh(q / r / blend))


def runner_head_torque(
    runner: FrancisRunner, flow: float, omega: float, opening: float
) -> tuple[float, float]:
    """Net head H [m] and shaft torque T [N m] at discharge Q, angular speed omega, opening Y.

    Parameters
    ----------
    runner : the design data
    flow : discharge Q [m^3/s], > 0 in the turbine direction
    omega : angular speed omega [rad/s], > 0 in the turbine direction
    opening : guide-vane opening Y [pu]

    Notes
    -----
    With the branches of the module docstring (t: turbine, r: reverse) and their weight s,
    g H = s (e_t + l_t) + (1 - s)(e_r - l_r) + k_f Q|Q|, T = s T_t + (1 - s) T_r
    - k_d omega|omega|.
    """
    p = runner
    u1, u2 = omega * p.r1, omega * p.r2
    cm1, cm2 = flow / p.inlet_area, flow / p.outlet_area
    cot_a = guide_vane_cotangent(opening, p.alpha1_r)
    cot_b1 = 1.0 / math.tan(math.radians(p.beta1))
    cot_b2 = 1.0 / math.tan(math.radians(p.beta2))
    # turbine flow: the vanes set the inlet swirl, the blades the outlet swirl
    cu1_t, cu2_t = cm1 * cot_a, u2 - cm2 * cot_b2
    loss_t = 0.5 * (cu1_t - u1 + cm1 * cot_b1) ** 2 + 0.5 * cu2_t**2
    gh_t = u1 * cu1_t - u2 * cu2_t + loss_t
    torque_t = WATER_DENSITY * flow * (p.r1 * cu1_t - p.r2 * cu2_t)
    # reverse flow: no swirl from the draft tube, the blades set the swirl leaving at r1
    cu1_r = u1 - cm1 * cot_b1
    loss_r = 0.5 * (cm2 * cot_b2 - u2) ** 2 + 0.5 * (cu1_r - cm1 * cot_a) ** 2
    gh_r = u1 * cu1_r - loss_r
    torque_r = WATER_DENSITY * flow * p.r1 * cu1_r
    s = flow_direction_weight(flow / p.Q_r, omega / p.omega_r, p.blend)
    gh = s * gh_t + (1.0 - s) * gh_r + p.k_f * flow * abs(flow)
    torque = s * torque_t + (1.0 - s) * torque_r - p.k_d * omega * abs(omega)
    return gh / GRAVITY, torque


def design_runner(
    H_r: float,
    Q_r: float,
    omega_r: float,
    M_r: float,
    r1: float,
    b1: float,
    r2: float,
    disc_friction: float = 0.02,
    blend: float = 0.05,
) -> FrancisRunner:
    """The runner whose best-efficiency point is the rated point (H_r, Q_r, omega_r, M_r).

    At the rated point the outlet has no swirl (c_u2 = 0 gives beta2), the inlet no shock
    (cot beta1 = (u1 - c_u1)/c_m1), the Euler torque rho Q_r r1 c_u1 is the rated torque plus
    the disc friction (gives c_u1, hence alpha1_r), and the wall friction k_f takes up the rest
    of the head: g H_r = u1 c_u1 + k_f Q_r^2.

    Parameters
    ----------
    H_r, Q_r, omega_r, M_r : rated head [m], discharge [m^3/s], speed [rad/s], torque [N m]
    r1, b1, r2 : inlet radius, inlet height, outlet radius [m]
    disc_friction : disc friction torque at rated speed as a fraction of M_r [-]
    blend : width of the blend of the two flow directions (:class:`FrancisRunner`) [-]
    """
    A1, A2 = 2.0 * math.pi * r1 * b1, math.pi * r2 * r2
    u1, u2 = omega_r * r1, omega_r * r2
    cm1, cm2 = Q_r / A1, Q_r / A2
    k_d = disc_friction * M_r / (omega_r * omega_r)
    cu1 = (M_r + k_d * omega_r * omega_r) / (WATER_DENSITY * Q_r * r1)
    if not 0.0 < cu1 < u1:
        raise ValueError(
            f"no runner of inlet radius r1 = {r1:g} m gives the rated torque with shockless "
            f"entry: c_u1 = {cu1:.4g} m/s must lie between 0 and u1 = {u1:.4g} m/s"
        )
    k_f = (GRAVITY * H_r - u1 * cu1) / (Q_r * Q_r)
    if not k_f > 0.0:
        raise ValueError(
            f"the Euler work u1 c_u1 = {u1 * cu1:.4g} J/kg exceeds g H_r = {GRAVITY * H_r:.4g}"
            " J/kg: no losses left for the rated efficiency; choose a smaller r1"
        )
    return FrancisRunner(
        r1=r1,
        b1=b1,
        r2=r2,
        beta1=math.degrees(math.atan2(cm1, u1 - cu1)),
        beta2=math.degrees(math.atan2(cm2, u2)),
        alpha1_r=math.degrees(math.atan2(cm1, cu1)),
        k_f=k_f,
        k_d=k_d,
        blend=blend,
        H_r=H_r,
        Q_r=Q_r,
        omega_r=omega_r,
        M_r=M_r,
    )


def per_unit_head_torque(
    runner: FrancisRunner, q: float, n: float, opening: float
) -> tuple[float, float]:
    """Per-unit head h = H/H_r and torque m = T/M_r at per-unit flow q, speed n, opening Y.

    The rated point (1, 1, 1) gives h = m = 1 up to the design's rounding (a few 1e-16):
    :func:`design_runner` makes it so, and the reverse triangles weigh ~1e-12 there.
    """
    H, T = runner_head_torque(runner, q * runner.Q_r, n * runner.omega_r, opening)
    return H / runner.H_r, T / runner.M_r


def efficiency(runner: FrancisRunner, flow: float, omega: float, opening: float) -> float:
    """Efficiency eta = omega T/(rho g Q H) [-] in turbine operation (Q, H > 0)."""
    H, T = runner_head_torque(runner, flow, omega, opening)
    return omega * T / (WATER_DENSITY * GRAVITY * flow * H)


#: Design data of the runner matched to the parameter set ``fit5`` (docs/characteristic.md,
#: The runner of fit5): radii and inlet height [m], disc friction [-], blend width [-].
FIT5_DESIGN: dict[str, float] = {
    "r1": 1.2,
    "b1": 0.35,
    "r2": 1.0,
    "disc_friction": 0.02,
    "blend": 0.05,
}
#: Openings of its table [pu]: dense where the vanes close, past the rated opening 1 for the
#: governor's load increases.
FIT5_OPENINGS: tuple[float, ...] = (
    0.02,
    0.04,
    0.07,
    0.1,
    0.15,
    0.2,
    0.25,
    0.3,
    0.4,
    0.5,
    0.6,
    0.7,
    0.8,
    0.9,
    1.0,
    1.1,
    1.2,
)


def fit5_runner() -> FrancisRunner:
    """The runner whose rated point is that of the unit of ``fit5``: H_r, Q_r (the elastic
    waterway's rated head and flow), omega_r and the torque base M_gB (the rated torque)."""
    from .parameters import parameter_values

    values = parameter_values("fit5")
    return design_runner(
        values["H_r"], values["Q_r"], values["omega_r"], values["M_gB"], **FIT5_DESIGN
    )
