"""The shaft linearised at a held rotation speed: matrices, whirl modes, unbalance response
(docs/model.md, Shaft forces to Equations of motion, and Numerical properties).

With the rotation held at omega [rad/s] (theta = omega t, theta'' = 0) the lateral Lagrange
equations of :class:`~.shafting.ShaftingModel` are M_s q'' = R(theta, omega, q, q', Q, H),
q = (x1, y1) [m]. Every force term of R is at most of first harmonic in theta: the unbalance,
misalignment and hydraulic imbalance rotate (cos theta, sin theta) and the pressure pulsation is
a stiffness k_w H cos(theta + xi) that varies at 1x. Split R into its average over a revolution,
R_bar(q, q'), and the rest:

* the **static equilibrium** q0 solves R_bar(q0, 0) = 0 (the blade force and the film's
  cross-coupled reaction to it: about 1 um);
* the **linear shaft** M q'' + C q' + K q = f(t) about q0 has M = M_s I (seal fluid mass
  included), K = -dR_bar/dq and C = -dR_bar/dq' by central finite differences of the reference
  force functions (:meth:`ShaftingModel.lateral_forces`): the oil film's damping 2 pi sigma and
  its cross-coupled stiffness pi sigma, the negative UMP stiffness kappa, the seal's direct
  K - m_f tau^2 w^2 and cross-coupled tau w D_s stiffness, its damping D_s and gyroscopic-like
  2 tau m_f w terms, the structural damping c and the bearings k1 + k2. The 1x pulsation
  stiffness averages to zero (a parametric term, left out of the linear model);
* the **1x forcing** f(t) = Re(F exp(i theta)) is the first harmonic of R(theta, q0, 0), i.e.
  (U_e w^2 - k2 r - K_h Q^2)(cos theta, sin theta) plus the pulsation acting on q0.

Averages and harmonics are taken over ``ANGLES`` equally spaced angles, exact for forces of
harmonic order below ``ANGLES``/2 in theta. No force formula is repeated here: everything is
evaluated through :meth:`ShaftingModel.lateral_forces`.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .formulation import PER_UNIT
from .shafting import ShaftingModel, ShaftingParameters
from .turbine import SurfaceCluster, turbine_torque

RPM = 60.0 / (2.0 * math.pi)
"""Revolutions per minute of one rad/s: rad/s -> r/min."""

ANGLES = 8
"""Rotation angles per revolution for the averages and the 1x harmonic."""
POSITION_STEP = 1e-9
"""Central-difference step in x1, y1 [m]. Small, because the seal's tau_f = tau0 (1 - e)^b
depends on |r1| and so has a kink at the centre: a step h evaluates it at e = h/c_s (error
b h/c_s = 2e-7 of the cross-coupling at 1 nm); forces stay ~1e9 times above round-off."""
VELOCITY_STEP = 1e-7
"""Central-difference step in dx1/dt, dy1/dt [m/s]."""
DEGENERATE = 1e-6
"""Two eigenvalues closer than this, relative to their size, are one double eigenvalue (the
isotropic shaft at standstill; finite differences split it by ~1e-8)."""

Hydraulics = Literal["rated", "affinity"]
"""How flow and head follow the rotation speed X [pu]: ``rated`` holds Q = H = 1 at every speed
(hydraulic forcing held, as on the rated-head line before the guide vanes move); ``affinity``
follows the similarity laws at constant opening, Q = X, H = X^2."""
HYDRAULICS: tuple[str, ...] = ("rated", "affinity")


def hydraulic_point(speed: float, hydraulics: Hydraulics = "rated") -> tuple[float, float]:
    """Flow and head (Q/Q_r, H/H_r) [pu] at rotation speed X = ``speed`` [pu]."""
    if hydraulics == "rated":
        return 1.0, 1.0
    if hydraulics == "affinity":
        return speed, speed * speed
    raise ValueError(f"hydraulics: expected one of {', '.join(HYDRAULICS)}, got {hydraulics!r}")


def _angles() -> np.ndarray:
    return 2.0 * np.pi * np.arange(ANGLES) / ANGLES


def averaged_force(
    model: ShaftingModel,
    omega: float,
    q: Sequence[float] | np.ndarray,
    flow_pu: float,
    head_pu: float,
) -> np.ndarray:
    """Revolution average R_bar of the lateral force (R_x, R_y) [N] at the lateral state
    q = (x1, y1, dx1/dt, dy1/dt) [m, m/s] and rotation speed ``omega`` [rad/s]."""
    x, y, vx, vy = map(float, q)
    total = np.zeros(2)
    for th in _angles():
        total += model.lateral_forces(float(th), omega, x, y, vx, vy, flow_pu, head_pu)
    return total / ANGLES


def first_harmonic(
    model: ShaftingModel,
    omega: float,
    q: Sequence[float] | np.ndarray,
    flow_pu: float,
    head_pu: float,
) -> np.ndarray:
    """Complex 1x amplitude F (2-vector) [N] of the lateral force at a fixed lateral state:
    R(theta) = R_bar + Re(F exp(i theta)) + higher harmonics."""
    x, y, vx, vy = map(float, q)
    out = np.zeros(2, dtype=complex)
    for th in _angles():
        r = np.array(model.lateral_forces(float(th), omega, x, y, vx, vy, flow_pu, head_pu))
        out += r * cmath.exp(-1j * float(th))
    return 2.0 * out / ANGLES


def static_equilibrium(
    model: ShaftingModel, omega: float, flow_pu: float, head_pu: float, tol: float = 1e-16
) -> tuple[float, float]:
    """Static equilibrium (x0, y0) [m]: R_bar(x0, y0, 0, 0) = 0, by Newton's method with a
    central-difference Jacobian (the averaged forces are nearly linear: 2-3 iterations)."""
    q = np.zeros(2)
    h = POSITION_STEP
    for _ in range(20):
        r = averaged_force(model, omega, (*q, 0.0, 0.0), flow_pu, head_pu)
        jac = np.empty((2, 2))
        for j in range(2):
            d = np.zeros(2)
            d[j] = h
            plus = averaged_force(model, omega, (*(q + d), 0.0, 0.0), flow_pu, head_pu)
            minus = averaged_force(model, omega, (*(q - d), 0.0, 0.0), flow_pu, head_pu)
            jac[:, j] = (plus - minus) / (2.0 * h)
        step = np.linalg.solve(jac, -r)
        q = q + step
        if np.max(np.abs(step)) < tol:
            break
    return float(q[0]), float(q[1])


@dataclass(frozen=True)
class LinearShaft:
    """The shaft linearised about its static equilibrium at one held rotation speed:
    M q'' + C q' + K q = Re(F exp(i omega t)), q = (x1, y1) - q0."""

    speed: float
    """Rotation speed X = omega/omega_r [pu]."""
    omega: float
    """Rotation speed omega [rad/s]."""
    flow_pu: float
    """Flow Q/Q_r at which the hydraulic terms are evaluated [pu]."""
    head_pu: float
    """Head H/H_r at which the hydraulic terms are evaluated [pu]."""
    equilibrium: tuple[float, float]
    """Static equilibrium (x0, y0) [m]."""
    M: np.ndarray
    """Mass matrix [kg] (2x2)."""
    C: np.ndarray
    """Damping matrix, with the skew-symmetric gyroscopic-like seal terms [N s/m] (2x2)."""
    K: np.ndarray
    """Stiffness matrix, with the skew-symmetric cross-coupled terms [N/m] (2x2)."""
    forcing: np.ndarray
    """Complex 1x force amplitude F (x, y) [N] at the equilibrium."""
    runner_offset: np.ndarray
    """Complex 1x amplitude of the runner's offset from the rotor centre, (r, -i r) [m]."""

    def state_matrix(self) -> np.ndarray:
        """A (4x4) of d/dt (x1, y1, dx1/dt, dy1/dt) = A (...) [1/s, 1/s^2]."""
        minv = np.linalg.inv(self.M)
        return np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ self.K, -minv @ self.C]])

    def response(self, omega: float | None = None, force: np.ndarray | None = None) -> np.ndarray:
        """Steady complex amplitude (X1, Y1) [m] of x1 - x0 = Re(X1 exp(i omega t)) ... under
        ``force`` (default :attr:`forcing`) at ``omega`` (default the rotation speed)."""
        w = self.omega if omega is None else omega
        f = self.forcing if force is None else force
        return np.linalg.solve(self.K - w * w * self.M + 1j * w * self.C, f)


def linearise(
    model: ShaftingModel,
    speed: float,
    hydraulics: Hydraulics = "rated",
) -> LinearShaft:
    """Linearise the shaft about its static equilibrium at rotation speed X = ``speed`` [pu]
    (rotation held), with flow and head from :func:`hydraulic_point`.

    Parameters
    ----------
    model : ShaftingModel
        The shaft (any formulation: only its force functions are used).
    speed : float
        Rotation speed X = omega/omega_r [pu], >= 0.
    hydraulics : {"rated", "affinity"}
        Flow and head against speed (:data:`Hydraulics`).
    """
    if not (speed >= 0.0 and math.isfinite(speed)):
        raise ValueError(f"speed: expected a finite rotation speed >= 0 pu, got {speed!r}")
    omega = model.params.omega_r * speed
    flow, head = hydraulic_point(speed, hydraulics)
    x0, y0 = static_equilibrium(model, omega, flow, head)
    q0 = np.array([x0, y0, 0.0, 0.0])
    jac = np.empty((2, 4))
    for j, h in enumerate((POSITION_STEP, POSITION_STEP, VELOCITY_STEP, VELOCITY_STEP)):
        d = np.zeros(4)
        d[j] = h
        plus = averaged_force(model, omega, q0 + d, flow, head)
        minus = averaged_force(model, omega, q0 - d, flow, head)
        jac[:, j] = (plus - minus) / (2.0 * h)
    runner = np.zeros(2, dtype=complex)
    for th in _angles():
        runner += np.array(model.runner_position(float(th), 0.0, 0.0)) * cmath.exp(-1j * th)
    return LinearShaft(
        speed=float(speed),
        omega=omega,
        flow_pu=flow,
        head_pu=head,
        equilibrium=(x0, y0),
        M=model.Ms * np.eye(2),
        C=-jac[:, 2:],
        K=-jac[:, :2],
        forcing=first_harmonic(model, omega, q0, flow, head),
        runner_offset=2.0 * runner / ANGLES,
    )


@dataclass(frozen=True)
class WhirlMode:
    """One damped mode lambda = s + i w_d (w_d > 0) of a :class:`LinearShaft`."""

    eigenvalue: complex
    """lambda [1/s]."""
    shape: np.ndarray
    """Complex (x1, y1) mode shape, normalised to unit length."""
    forward_fraction: float
    """|X + iY|^2 / (|X + iY|^2 + |X - iY|^2): 1 pure forward (with the rotation), 0 pure
    backward, 0.5 a planar (straight-line) orbit."""

    @property
    def frequency(self) -> float:
        """Damped natural frequency w_d = Im lambda [rad/s]."""
        return self.eigenvalue.imag

    @property
    def damping_ratio(self) -> float:
        """zeta = -Re lambda / |lambda| [-] (negative: unstable)."""
        return -self.eigenvalue.real / abs(self.eigenvalue)

    @property
    def log_decrement(self) -> float:
        """Logarithmic decrement delta = -2 pi Re lambda / Im lambda [-] (negative: unstable)."""
        return -2.0 * math.pi * self.eigenvalue.real / self.eigenvalue.imag


def whirl_modes(shaft: LinearShaft) -> tuple[WhirlMode, WhirlMode]:
    """The two damped lateral modes, (forward, backward): of the two, the one whose orbit turns
    more with the rotation is called forward (:attr:`WhirlMode.forward_fraction`). At standstill
    the isotropic shaft has one double eigenvalue; its eigenspace is split into the circular
    forward and backward orbits."""
    vals, vecs = np.linalg.eig(shaft.state_matrix())
    keep = [k for k in range(4) if vals[k].imag > 0.0]
    if len(keep) != 2:
        raise ArithmeticError(
            f"shaft at X = {shaft.speed:.4g} pu is not underdamped: eigenvalues {vals}"
        )
    pairs = [(complex(vals[k]), vecs[:2, k]) for k in keep]
    scale = max(abs(pairs[0][0]), abs(pairs[1][0]))
    if abs(pairs[0][0] - pairs[1][0]) < DEGENERATE * scale:  # repeated: circular basis
        lam = 0.5 * (pairs[0][0] + pairs[1][0])
        pairs = [(lam, np.array([1.0, -1j])), (lam, np.array([1.0, 1j]))]
    modes = []
    for lam, v in pairs:
        v = np.asarray(v, dtype=complex) / np.linalg.norm(v)
        fw, bw = abs(v[0] + 1j * v[1]) ** 2, abs(v[0] - 1j * v[1]) ** 2
        modes.append(WhirlMode(lam, v, float(fw / (fw + bw))))
    modes.sort(key=lambda m: -m.forward_fraction)
    return modes[0], modes[1]


def orbit_amplitudes(amplitude: np.ndarray) -> tuple[float, float, float]:
    """|X|, |Y| and the semi-major axis of the elliptic orbit (Re(X e^{i phi}), Re(Y e^{i phi}))
    [m] of a complex amplitude (X, Y)."""
    x, y = complex(amplitude[0]), complex(amplitude[1])
    major = math.sqrt(0.5 * (abs(x) ** 2 + abs(y) ** 2 + abs(x * x + y * y)))
    return abs(x), abs(y), major


def runaway_speed(runner: SurfaceCluster, opening: float = 1.0, head_pu: float = 1.0) -> float:
    """Steady runaway speed X [pu]: the zero-torque line M(X, Y, H) = 0 of the per-unit turbine
    (Eq. 28) of ``runner`` (its coefficients of Eq. 2) at opening Y [pu] and head H [pu],
    default full opening and rated head (a steady rigid water column has H = 1)."""

    def torque(x: float) -> float:
        return turbine_torque(runner, x, opening, head_pu, 0.0, PER_UNIT)

    from scipy.optimize import brentq  # imported when a root is sought, not with the module

    return float(brentq(torque, 1.0, 10.0, xtol=1e-12))


def crossings(
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    refine: Callable[[float], float] | None = None,
) -> list[float]:
    """Abscissae where the sampled function y(x) changes sign, by linear interpolation, then
    refined by Brent's method on ``refine`` (the function itself) where given."""
    xs, ys = np.asarray(x, float), np.asarray(y, float)
    out = []
    for k in range(len(xs) - 1):
        a, b = ys[k], ys[k + 1]
        if a == 0.0:
            out.append(float(xs[k]))
        elif a * b < 0.0:
            root = xs[k] - a * (xs[k + 1] - xs[k]) / (b - a)
            if refine is not None:
                from scipy.optimize import brentq

                root = brentq(refine, xs[k], xs[k + 1], xtol=1e-10)
            out.append(float(root))
    if len(ys) and ys[-1] == 0.0:
        out.append(float(xs[-1]))
    return out


def shaft_model(params: ShaftingParameters) -> ShaftingModel:
    """The :class:`ShaftingModel` whose forces are linearised (formulation per-unit)."""
    return ShaftingModel(params, PER_UNIT)
