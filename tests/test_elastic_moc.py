"""The elastic penstock's method of characteristics against the physics: Joukowsky rise, wave
period 4L/a, the rigid column as a grows, convergence in N, boundary conditions, grid check."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from elastic_support import (
    ValveLine,
    crossing_period,
    grid_errors,
    linear_law,
    observed_orders,
    rigid_limit_errors,
)

from hydrocosim.fmus.physics import moc, turbine
from hydrocosim.fmus.physics.errors import ModelRangeError

PAPER = turbine.SurfaceCluster.paper()


def test_instantaneous_closure_gives_the_joukowsky_rise():
    line = ValveLine(reaches=32)
    t, h, q = line.run(None, 1.5 * line.length / line.wave_speed)
    joukowsky = line.wave_speed * line.velocity / line.g  # dh = a dV/g
    rise = h[1:] - line.valve_head
    # the whole first half period (t < 2L/a) holds the Joukowsky rise at the valve
    first = t[1:] < 2 * line.length / line.wave_speed - 1e-12
    assert rise[first] == pytest.approx(joukowsky, rel=0.01)
    assert np.all(q[1:] == 0.0)
    # the front reaches the middle of the pipe after L/(2a), not before
    tm, hm, _ = line.run(None, line.length / line.wave_speed, probe=line.reaches // 2)
    before = tm < 0.5 * line.length / line.wave_speed - 1e-12
    assert np.all(np.abs(hm[before] - hm[0]) < 1e-9)
    assert hm[-1] - hm[0] == pytest.approx(joukowsky, rel=0.01)


@pytest.mark.parametrize("reaches", [8, 32])
def test_pressure_oscillates_with_period_4L_over_a(reaches):
    line = ValveLine(reaches=reaches)
    t, h, _ = line.run(None, 20 * line.length / line.wave_speed)
    period = crossing_period(t, h - line.valve_head)
    assert period == pytest.approx(4 * line.length / line.wave_speed, rel=0.01)
    # frictionless: the amplitude does not decay
    assert h.max() - line.valve_head == pytest.approx(line.valve_head - h.min(), rel=1e-9)


def test_period_with_friction_is_still_4L_over_a():
    line = ValveLine(reaches=16, friction=0.02)
    t, h, _ = line.run(None, 20 * line.length / line.wave_speed)
    reservoir = line.reservoir_head  # after closure the line comes to rest at this head
    assert crossing_period(t, h - reservoir) == pytest.approx(
        4 * line.length / line.wave_speed, rel=0.01
    )
    assert np.ptp(h[-40:]) < np.ptp(h[:40])  # friction damps the waves


def test_slow_closure_converges_to_the_rigid_column_as_a_grows():
    """Linear closure in T_c = 10 s >> 2L/a: the head history at the valve converges to the
    rigid column's at second order in 1/a (observed 1.51, 1.73, 1.85, 1.92 for a = 1000 ...
    16000 m/s; docs/elastic.md)."""
    errors = rigid_limit_errors([1000.0, 2000.0, 4000.0, 8000.0, 16000.0])
    assert all(b < a for a, b in itertools.pairwise(errors))
    orders = observed_orders(errors)
    assert 1.7 < orders[-1] < 2.3
    assert errors[-1] < 0.01  # within 1 % of the rise at a = 16000 m/s
    assert errors[0] > 0.02  # at a real wave speed the waves are visible


def test_results_converge_as_N_doubles():
    """With friction the MOC converges at first order in N (explicit friction at the foot of
    the characteristic): observed orders 1.14, 1.11, 1.10, 1.22 (docs/elastic.md)."""
    errors = grid_errors([8, 16, 32, 64, 128])
    assert all(b < a for a, b in itertools.pairwise(errors))
    for order in observed_orders(errors):
        assert 0.9 < order < 1.5


def test_frictionless_moc_is_exact_at_common_times():
    """Courant number 1 without friction: characteristics carry their invariants exactly, so
    a coarse and a fine grid agree at the coarse grid's times (to round-off)."""
    law = linear_law(1.5)
    coarse, fine = ValveLine(reaches=8), ValveLine(reaches=64)
    tc, hc, _ = coarse.run(law, 6.0)
    tf, hf, _ = fine.run(law, 6.0)
    idx = np.round(tc / fine.dt).astype(int)
    assert np.allclose(tf[idx], tc, atol=1e-12)
    assert np.max(np.abs(hc - hf[idx])) < 1e-9 * coarse.valve_head


def test_steady_state_stays_steady():
    line = ValveLine(reaches=12, friction=0.02)
    _, h, q = line.run(lambda t: 1.0, 5.0)
    assert np.max(np.abs(h - line.valve_head)) < 1e-9
    assert np.max(np.abs(q - line.flow)) < 1e-12


def test_valve_boundary_solves_its_equation_in_both_directions():
    B, Hd = 50.0, 10.0
    for cp in (30.0, 10.5, 9.0, -20.0):
        for k in (0.0, 1e-3, 2.0, 1e6):
            H, Q = moc.valve_boundary(cp, B, Hd, k)
            assert pytest.approx(cp - B * Q, abs=1e-12) == H
            assert H - Hd == pytest.approx(k * Q * abs(Q), rel=1e-9, abs=1e-9)
    assert moc.valve_boundary(30.0, B, Hd, math.inf) == (30.0, 0.0)
    assert math.isinf(moc.orifice_loss(0.0, 1.0, 100.0))


@pytest.mark.parametrize(("formulation", "rated"), [("deviation", 0.0), ("per-unit", 1.0)])
def test_turbine_boundary_meets_the_turbine_and_the_characteristic(formulation, rated):
    """The closed form satisfies both the C+ characteristic and the turbine's Eq. 3."""
    H_r, Q_r, B = 60.0, 27.7, 13.8
    rng = np.random.default_rng(3)
    for x, y, cp in rng.uniform([-0.2, 0.05, 200.0], [0.6, 1.0, 600.0], size=(30, 3)):
        speed, opening = rated + x, (y if formulation == "per-unit" else 0.4 * (y - 0.6))
        H, Q = moc.turbine_boundary(PAPER, cp, B, speed, opening, H_r, Q_r, formulation)
        assert pytest.approx(cp - B * Q, rel=1e-12) == H
        q = Q / Q_r - (1.0 - rated)
        h = turbine.turbine_head(PAPER, q, speed, opening, formulation)
        assert h == pytest.approx(H / H_r - (1.0 - rated), rel=1e-10, abs=1e-12)
    # at rated the node is steady: H = H_r, Q = Q_r when C_P = H_r + B Q_r
    H, Q = moc.turbine_boundary(PAPER, H_r + B * Q_r, B, rated, rated, H_r, Q_r, formulation)
    assert (pytest.approx(H_r), pytest.approx(Q_r)) == (H, Q)


def test_turbine_boundary_refuses_a_singular_turbine():
    with pytest.raises(ModelRangeError, match="e_qh"):
        moc.turbine_boundary(PAPER, 100.0, 10.0, 0.0, -0.5, 60.0, 27.7, "deviation")


def test_grid_check_gives_one_line_errors():
    assert moc.check_grid(300.0, 1200.0, 25) == pytest.approx(0.01)
    assert moc.check_grid(300.0, 1200.0, 25, 0.01) == pytest.approx(0.01)
    with pytest.raises(ValueError, match=r"Courant number .* = 1\.1 must be 1") as err:
        moc.check_grid(300.0, 1200.0, 25, 0.011)
    assert "moc_step = L_p/(N_p*a_p) = 0.01 s" in str(err.value)
    assert "\n" not in str(err.value)
    with pytest.raises(ValueError, match="whole number"):
        moc.check_grid(300.0, 1200.0, 2.5)
    with pytest.raises(ValueError, match="wave speed a_p must be > 0"):
        moc.check_grid(300.0, 0.0, 4)


def test_area_and_water_starting_time_are_inverse():
    A = moc.area_for_water_starting_time(300.0, 27.7, 60.0, 2.0)
    assert moc.water_starting_time(300.0, A, 27.7, 60.0) == pytest.approx(2.0, rel=1e-14)
    assert moc.area_diameter(A) == pytest.approx(2.998, abs=1e-3)
