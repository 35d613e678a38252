"""The shaft linearised at a held rotation speed (hydrocosim.fmus.physics.rotor_linear) against
analytic solutions and finite differences of the full right-hand side.

Analytic model. The runner centre is tied to the rotor centre (x2 = x1 + r cos theta), so the
lateral motion is that of one lumped body of mass M_s = m1 + m2 + m_f on the bearings k1 + k2.
Without the nonlinear forces (oil film mu = 0, UMP I_j = 0, seal K0 = D0 = m_f = 0, pulsation
k_w = 0, blade force B0 = 0), x1 and y1 decouple into two identical oscillators

    M_s x'' + c x' + (k1 + k2) x = 0,   lambda = -c/(2 M_s) +- i sqrt((k1 + k2)/M_s - (c/2M_s)^2),

a double pair (forward and backward whirl at the same frequency). With all forces at the centre
(B0 = 0: the static equilibrium is the origin) the shaft stays isotropic and z = x1 + i y1 obeys

    M_s z'' + (C - i g) z' + (K - i k_c) z = 0,

C = c + D0 sqrt(H) + 2 pi sigma, g = 2 tau0 m_f w, K = k1 + k2 - kappa(0) + K0 H - m_f tau0^2 w^2,
k_c = pi sigma + tau0 w D0 sqrt(H), where the literal oil film at small orbits is
F = pi sigma (-(y + 2 x'), x - 2 y') (Eq. 14-15 with Delta -> 1, G -> pi) and
kappa(0) = R L pi k_j^2 I_j^2 mu0 / (2 delta0^3) (Eq. 12-13): the roots of the complex quadratic
are the forward (Im > 0) and backward whirl eigenvalues.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hydrocosim.fmus.physics import rotor_linear as rl
from hydrocosim.fmus.physics.initial_state import periodic_orbit
from hydrocosim.fmus.physics.integrators import rk4_step
from hydrocosim.fmus.physics.turbine import SurfaceCluster
from hydrocosim.unit.rotor import shaft_parameters

LINEAR_ONLY = {"mu": 0.0, "I_j": 0.0, "K0": 0.0, "D0": 0.0, "m_f": 0.0, "k_w": 0.0, "B0": 0.0}
"""Overrides that remove the nonlinear forces and every cross-coupling."""


def _model(**overrides: float):
    return rl.shaft_model(shaft_parameters("table1", overrides))


def _eigenvalues(shaft: rl.LinearShaft) -> np.ndarray:
    vals = np.linalg.eigvals(shaft.state_matrix())
    return np.sort_complex(vals[vals.imag > 0])


@pytest.mark.parametrize(
    "extra", [{}, {"k1": 3.0e7, "m2": 2.0e5, "c": 1.0e6}], ids=["table1", "other-shaft"]
)
@pytest.mark.parametrize("speed", [0.0, 0.4, 1.0, 2.5])
def test_without_nonlinear_forces_the_eigenvalues_are_the_lumped_two_mass_model(extra, speed):
    model = _model(**LINEAR_ONLY, **extra)
    p = model.params
    ms = p.m1 + p.m2  # m_f = 0
    decay = p.c / (2.0 * ms)
    expected = complex(-decay, math.sqrt((p.k1 + p.k2) / ms - decay**2))
    shaft = rl.linearise(model, speed)
    np.testing.assert_allclose(_eigenvalues(shaft), [expected, expected], rtol=1e-7)
    assert shaft.equilibrium == pytest.approx((0.0, 0.0), abs=1e-15)
    fw, bw = rl.whirl_modes(shaft)
    assert fw.frequency == pytest.approx(expected.imag, rel=1e-7)
    assert bw.frequency == pytest.approx(expected.imag, rel=1e-7)
    assert fw.log_decrement == pytest.approx(2 * math.pi * decay / expected.imag, rel=1e-6)


@pytest.mark.parametrize("speed", [0.2, 0.4238, 1.0, 1.8])
@pytest.mark.parametrize("hydraulics", ["rated", "affinity"])
def test_full_isotropic_shaft_matches_the_complex_quadratic(speed, hydraulics):
    model = _model(B0=0.0)
    p = model.params
    w = p.omega_r * speed
    _, head = rl.hydraulic_point(speed, hydraulics)
    sigma = p.mu * w * p.R_b * p.L_b * (p.R_b / p.h_oil) ** 2 * (p.L_b / (2 * p.R_b)) ** 2
    kappa0 = p.R * p.L * math.pi * p.k_j**2 * p.I_j**2 * p.mu0 / (2 * p.delta0**3)
    ms = p.m1 + p.m2 + p.m_f
    c = p.c + p.D0 * math.sqrt(head) + 2 * math.pi * sigma
    g = 2 * p.tau0 * p.m_f * w
    k = p.k1 + p.k2 - kappa0 + p.K0 * head - p.m_f * (p.tau0 * w) ** 2
    kc = math.pi * sigma + p.tau0 * w * p.D0 * math.sqrt(head)
    roots = np.roots([ms, c - 1j * g, k - 1j * kc])  # z ~ exp(lambda t)
    forward = roots[np.argmax(roots.imag)]
    backward = np.conj(roots[np.argmin(roots.imag)])  # z-bar whirls against the rotation
    fw, bw = rl.whirl_modes(rl.linearise(model, speed, hydraulics))
    assert fw.eigenvalue == pytest.approx(forward, rel=1e-7)
    assert bw.eigenvalue == pytest.approx(backward, rel=1e-7)
    assert fw.forward_fraction > 0.999 and bw.forward_fraction < 0.001
    # the oil film and seal cross-coupling destabilise the forward whirl, stabilise the backward
    assert fw.log_decrement < bw.log_decrement


def test_linearisation_matches_finite_differences_of_the_full_right_hand_side():
    """A of the linear shaft against central differences of ShaftingModel.derivatives (the
    3x3 Lagrange solve), averaged over a revolution, with the rotation held by an infinite
    rotational inertia (T_ab = 1e12 s: theta'' = 0)."""
    model = _model(T_ab=1e12)
    shaft = rl.linearise(model, 1.0)
    x0, y0 = shaft.equilibrium
    base = np.array([1.0, 0.0, x0, y0, 0.0, 0.0])  # (X, theta, x1, y1, dx1/dt, dy1/dt)
    steps = (1e-7, 1e-7, 1e-7, 1e-7)
    jac = np.zeros((4, 4))
    angles = 2 * np.pi * np.arange(16) / 16
    for theta in angles:
        for j, h in enumerate(steps):
            plus, minus = base.copy(), base.copy()
            plus[1] = minus[1] = theta
            plus[2 + j] += h
            minus[2 + j] -= h
            fp = model.derivatives(plus, 0.0, 0.0, 1.0, 1.0)
            fm = model.derivatives(minus, 0.0, 0.0, 1.0, 1.0)
            jac[:, j] += (np.array(fp[2:]) - np.array(fm[2:])) / (2 * h) / angles.size
    a = shaft.state_matrix()
    # stiffness block ~72 1/s^2, damping block ~0.6 1/s, cross terms ~3e-1 and ~2e-4
    np.testing.assert_allclose(a[2:, :2], jac[2:, :2], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(a[2:, 2:], jac[2:, 2:], rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(a[:2], jac[:2], atol=1e-12)
    # and the 1x forcing is the rotating U_e w^2 - k2 r - K_h Q^2 (+ the pulsation on q0, ~1 N)
    f = model.Ue * 400.0 - model.k2r - model.params.K_h
    np.testing.assert_allclose(shaft.forcing, [f, -1j * f], rtol=0, atol=2.0)


def _linear_time_response(model, shaft: rl.LinearShaft, t_end: float) -> tuple:
    """Integrate M q'' = R(theta, q0, 0) - K (q - q0) - C q' with R from the reference force
    functions (the same forces, linearised about q0), from rest at q0."""
    w = shaft.omega
    q0 = np.array(shaft.equilibrium)
    minv = np.linalg.inv(shaft.M)

    def rhs(t, s):
        r = np.array(model.lateral_forces(w * t, w, *q0, 0.0, 0.0, 1.0, 1.0))
        acc = minv @ (r - shaft.K @ (s[:2] - q0) - shaft.C @ s[2:])
        return np.concatenate([s[2:], acc])

    sol = solve_ivp(
        rhs, (0.0, t_end), [*q0, 0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-14,
        max_step=0.02, dense_output=True,
    )  # fmt: skip
    assert sol.success
    return sol, q0


def test_rated_unbalance_response_matches_the_linear_time_response_and_the_nonlinear_orbit():
    model = _model()
    shaft = rl.linearise(model, 1.0)
    z = shaft.response()
    predicted = abs(z[0])
    # time response: the free whirl (decay 0.3 1/s) is gone after 60 s
    sol, q0 = _linear_time_response(model, shaft, 60.0)
    t = np.linspace(55.0, 60.0, 20001)
    steady = np.max(np.abs(sol.sol(t)[0] - q0[0]))
    assert steady == pytest.approx(predicted, rel=0.02)
    assert steady == pytest.approx(predicted, rel=1e-5)  # in fact to the integrator's accuracy
    # the full nonlinear steady orbit (shooting, docs/model.md, Initial state): max |x1| = 0.205 mm
    # with table1
    s = list(periodic_orbit(model))
    w = model.params.omega_r
    n = 2000
    h = 2 * math.pi / w / n

    def f(t, s):
        rx, ry = model.lateral_forces(w * t, w, s[0], s[1], s[2], s[3], 1.0, 1.0)
        return [s[2], s[3], rx / model.Ms, ry / model.Ms]

    xs = [s[0]]
    for i in range(n):
        s = rk4_step(f, i * h, s, h)
        xs.append(s[0])
    xs = np.array(xs[:-1])
    nonlinear_max = float(np.max(np.abs(xs)))
    nonlinear_1x = 2 * abs(np.fft.rfft(xs)[1]) / n
    linear_max = abs(shaft.equilibrium[0]) + predicted
    assert nonlinear_max * 1e3 == pytest.approx(0.205, abs=5e-4)
    # the 1x amplitudes agree to 1e-4; the maxima differ by the mean offset that the 1x
    # pressure pulsation k_w H cos(theta + xi) x1 rectifies out of the orbit (+0.8 um): 0.4 %
    assert nonlinear_1x == pytest.approx(predicted, rel=1e-4)
    assert nonlinear_max / linear_max - 1 == pytest.approx(0.0043, abs=0.001)


def test_whirl_classification_and_standstill_degeneracy():
    model = _model()
    fw, bw = rl.whirl_modes(rl.linearise(model, 0.0))
    # at standstill sigma = 0 and tau w = 0: no cross-coupling, one double eigenvalue
    assert fw.eigenvalue == pytest.approx(bw.eigenvalue, rel=1e-6)
    assert fw.forward_fraction == pytest.approx(1.0) and bw.forward_fraction == pytest.approx(0.0)
    x, y, major = rl.orbit_amplitudes(np.array([1.0, -1j]))
    assert (x, y, major) == pytest.approx((1.0, 1.0, 1.0))
    x, y, major = rl.orbit_amplitudes(np.array([3.0, 4.0]))  # a straight line at 53 deg
    assert major == pytest.approx(5.0)


def test_runaway_speed_is_the_zero_torque_line():
    from hydrocosim.fmus.physics.turbine import SurfaceCluster, turbine_torque

    runner = SurfaceCluster.paper()
    x = rl.runaway_speed(runner)
    assert turbine_torque(runner, x, 1.0, 1.0, 0.0, "per-unit") == pytest.approx(0.0, abs=1e-12)
    # M = 1 - 0.08 (X^2 - 1) - 0.3 (X - 1) at Y = H = 1: 0.08 X^2 + 0.3 X - 1.38 = 0
    assert x == pytest.approx((-0.3 + math.sqrt(0.09 + 4 * 0.08 * 1.38)) / 0.16, rel=1e-12)


def test_bad_speed_and_hydraulics_are_refused():
    model = _model()
    with pytest.raises(ValueError, match="speed"):
        rl.linearise(model, -0.1)
    with pytest.raises(ValueError, match="hydraulics"):
        rl.linearise(model, 1.0, "runaway")  # type: ignore[arg-type]


def test_runaway_speed_follows_the_runner():
    """Another runner's zero-torque line: M = 1 + e_x1 (X^2 - 1)/2 + e_x0 (X - 1) at Y = H = 1,
    a quadratic in X."""
    from native_support import OTHER_RUNNER as r

    a, b, c = 0.5 * r.e_x1, r.e_x0, 1.0 - 0.5 * r.e_x1 - r.e_x0
    root = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert rl.runaway_speed(r) == pytest.approx(root, rel=1e-12)
    assert abs(rl.runaway_speed(r) - rl.runaway_speed(SurfaceCluster.paper())) > 0.1
