"""Turbine and penstock: rated equilibrium, repaired Eq. 3, continuity across region switches,
and agreement of the algebraic torque with the paper's ODE form (Eq. 8/28)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from native_support import OTHER_RUNNER
from scipy.integrate import solve_ivp

from hydrocosim.fmus.physics import penstock, turbine
from hydrocosim.fmus.physics.governor import ClosureLaw

PAPER = turbine.SurfaceCluster.paper()


@pytest.mark.parametrize(("formulation", "rated"), [("deviation", 0.0), ("per-unit", 1.0)])
def test_rated_point_is_steady(formulation, rated):
    head = turbine.turbine_head(PAPER, rated, rated, rated, formulation)
    assert head == pytest.approx(rated, abs=1e-15)
    assert penstock.flow_derivative(head, 0.8, formulation) == pytest.approx(0.0, abs=1e-15)
    torque = turbine.turbine_torque(PAPER, rated, rated, head, 0.0, formulation)
    assert torque == pytest.approx(rated, abs=1e-15)


@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
def test_flow_head_relation_of_repaired_eq3(formulation):
    rng = np.random.default_rng(1)
    for x, y, q in rng.uniform([-0.3, 0.05, -0.5], [0.8, 1.0, 1.2], size=(50, 3)):
        h = turbine.turbine_head(PAPER, q, x, y, formulation)
        h_dev = h if formulation == "deviation" else h - 1.0
        # q = q_s(x, y) + e_qh(y) h : a positive head coefficient (Eq. 2, e_qh = 0.17 + 0.4y)
        assert q == pytest.approx(
            turbine.flow_at_rated_head(PAPER, x, y) + (0.17 + 0.4 * y) * h_dev, rel=1e-13, abs=1e-13
        )
        # the flow rises with the head at fixed speed and opening
        assert turbine.turbine_head(PAPER, q + 0.01, x, y, formulation) > h


def test_head_rate_formula_of_eq8_is_derivative_of_algebraic_head():
    """Eq. 8's dh/dt is d/dt of h = (q - q_s)/e_qh along any path (docs/model.md, Repairs G2)."""
    t = np.linspace(0.0, 2.0, 2001)
    x, y, q = 0.1 * np.sin(t), 0.3 + 0.2 * np.cos(1.3 * t), 0.2 * np.sin(0.7 * t)
    xd, yd, qd = 0.1 * np.cos(t), -0.26 * np.sin(1.3 * t), 0.14 * np.cos(0.7 * t)
    a = 0.17 + 0.4 * y
    hd_paper = (
        a * (qd - 1.65 * yd + y * yd + 0.15 * xd)
        - (0.4 * q * yd - 0.66 * y * yd + 0.2 * yd * y**2 + 0.06 * x * yd)
    ) / a**2
    h = np.array([turbine.turbine_head(PAPER, *v, "deviation") for v in zip(q, x, y, strict=True)])
    np.testing.assert_allclose(np.gradient(h, t)[5:-5], hd_paper[5:-5], atol=2e-6)


@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
@pytest.mark.parametrize("limit", PAPER.region_limits)
@pytest.mark.parametrize("speed", [-0.1, 0.0, 0.3, 1.0, 1.4])
def test_torque_continuous_across_region_limit(formulation, limit, speed):
    head = 0.07 if formulation == "deviation" else 1.07
    eps = 1e-9
    below, above = limit - eps, limit + eps
    d_below = 0.013
    d_above = turbine.region_switch_offset(PAPER, d_below, speed, below, above, formulation)
    m_below = turbine.turbine_torque(PAPER, speed, below, head, d_below, formulation)
    m_above = turbine.turbine_torque(PAPER, speed, above, head, d_above, formulation)
    assert abs(m_above - m_below) < 1e-7
    # without the offset the torque would jump by (c+ - c-) g
    jump = abs(turbine.turbine_torque(PAPER, speed, above, head, d_below, formulation) - m_below)
    g = abs(turbine.opening_term_factor(PAPER, speed, limit, formulation))
    assert jump == pytest.approx(
        abs(np.diff(PAPER.region_coefficients)[PAPER.region_limits.index(limit)]) * g, rel=1e-6
    )
    # and going back restores the offset
    assert turbine.region_switch_offset(PAPER, d_above, speed, above, below, formulation) == (
        pytest.approx(d_below, abs=1e-15)
    )


def test_offset_path_over_both_limits_equals_two_single_switches():
    d2 = turbine.region_switch_offset(PAPER, 0.0, 0.2, 0.9, 0.5, "per-unit")
    d1 = turbine.region_switch_offset(PAPER, 0.0, 0.2, 0.9, 0.7, "per-unit")
    d1 = turbine.region_switch_offset(PAPER, d1, 0.2, 0.7, 0.5, "per-unit")
    assert d2 == pytest.approx(d1, rel=1e-15)


def test_algebraic_torque_matches_paper_ode_form_eq28():
    """Integrating Eq. 28 (dX, dQ, dH, dM as ODEs) equals the algebraic form with offset D."""
    law = ClosureLaw.from_points([(0, 1), (4, 0.5), (20, 0)])
    T_w, T_ab = 2.0, 8.0

    def slope(t):
        return (law.opening(t + 1e-7) - law.opening(t - 1e-7)) / 2e-7

    def ode(t, s):
        X, Q, H, M = s
        Y, Yd = law.opening(t), slope(t)
        a = 0.17 + 0.4 * Y
        Xd = M / T_ab
        Qd = -(Q - 1.65 * Y + 0.5 * Y * Y + 0.15 * X) / (a * T_w)
        Hd = (
            a * (Qd - 1.65 * Yd + Y * Yd + 0.15 * Xd)
            - (0.4 * Q * Yd - 0.66 * Y * Yd + 0.2 * Yd * Y * Y + 0.06 * X * Yd)
        ) / a**2
        c = turbine.opening_coefficient(PAPER, Y)
        Md = (
            -0.16 * X * Xd
            - 0.3 * Xd
            + 1.67 * Yd * H
            + 1.67 * Y * Hd
            + c * ((1 - 0.6 * X) * Yd - 0.6 * Xd * (Y - 1))
        )
        return [Xd, Qd, Hd, Md]

    assert_algebraic_form_integrates(PAPER, law, ode, T_w, T_ab, 10.0)


@pytest.mark.parametrize("name", ["paper", "other"])
def test_algebraic_torque_of_any_runner_integrates_its_rates(name):
    """For any coefficients the algebraic per-unit torque with the offset D is the integral of
    its rate along the solution, d/dt of Eq. 28 written with the runner's symbols:
    dM = e_x1 X dX + e_x0 dX + e_h1 (H dY + Y dH) + c [(1 - c_yx X) dY - c_yx dX (Y - 1)]."""
    r = PAPER if name == "paper" else OTHER_RUNNER
    law = ClosureLaw.from_points([(0, 1), (3, 0.45), (12, 0.1)])
    T_w, T_ab = 1.5, 6.0

    def slope(t):
        return (law.opening(t + 1e-7) - law.opening(t - 1e-7)) / 2e-7

    def ode(t, s):
        X, Q, H, M = s
        Y, Yd = law.opening(t), slope(t)
        a = r.e_qh0 + r.e_qh1 * Y
        qs = r.e_qy0 * Y + 0.5 * r.e_qy1 * Y * Y + r.e_qx * X
        Xd = M / T_ab
        Qd = -(Q - qs) / (a * T_w)
        qsd = (r.e_qy0 + r.e_qy1 * Y) * Yd + r.e_qx * Xd
        Hd = (a * (Qd - qsd) - (Q - qs) * r.e_qh1 * Yd) / a**2
        c = turbine.opening_coefficient(r, Y)
        Md = (
            r.e_x1 * X * Xd
            + r.e_x0 * Xd
            + r.e_h1 * (Yd * H + Y * Hd)
            + c * ((1 - r.c_yx * X) * Yd - r.c_yx * Xd * (Y - 1))
        )
        return [Xd, Qd, Hd, Md]

    assert_algebraic_form_integrates(r, law, ode, T_w, T_ab, 8.0)


def assert_algebraic_form_integrates(runner, law, ode, T_w, T_ab, t_end):
    """Integrate the torque-rate ODE (X, Q, H, M) and the algebraic form with the offset D
    (X, Q) through the closure law: the same speed and flow at every crossing and the end."""
    crossings = sorted(law.crossing_times(runner.y_b2) + law.crossing_times(runner.y_b1))
    state = {"region": 2, "D": 0.0}

    def algebraic(t, s):
        X, Q = s
        Y = law.opening(t)
        H = turbine.turbine_head(runner, Q, X, Y, "per-unit")
        M = turbine.turbine_torque(runner, X, Y, H, state["D"], "per-unit", state["region"])
        return [M / T_ab, penstock.flow_derivative(H, T_w, "per-unit")]

    edges = [0.0, *sorted({*crossings, *law.times[1:-1]}), t_end]
    s_ode, s_alg = [1.0, 1.0, 1.0, 1.0], [1.0, 1.0]
    for t0, t1 in itertools.pairwise(edges):
        kw = {"rtol": 1e-11, "atol": 1e-12, "method": "DOP853"}
        s_ode = solve_ivp(ode, (t0, t1), s_ode, **kw).y[:, -1]
        s_alg = solve_ivp(algebraic, (t0, t1), s_alg, **kw).y[:, -1]
        if t1 in crossings:
            new = turbine.opening_region(runner, law.opening(t1 + 1e-6))
            state["D"] = turbine.region_change_offset(
                runner, state["D"], s_alg[0], state["region"], new, "per-unit"
            )
            state["region"] = new
        np.testing.assert_allclose(s_alg, s_ode[:2], atol=1e-7)
    assert state["region"] == 0  # both limits were crossed
