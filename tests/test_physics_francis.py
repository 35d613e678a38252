"""The Francis runner model (fmus/physics/francis.py): its design point is the rated point of
fit5, it obeys the affinity laws exactly, it creates no energy in any quadrant, its zero-flow
state is the forced vortex with the disc friction, and its runaway, locked-rotor and nozzle
behaviour are those of a Francis turbine of its specific speed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from hydrocosim.fmus.physics import francis
from hydrocosim.fmus.physics.parameters import parameter_values


@pytest.fixture(scope="module")
def runner() -> francis.FrancisRunner:
    return francis.fit5_runner()


def flow_at_head(runner, n: float, y: float, h: float = 1.0) -> float:
    """Per-unit flow at which the runner has head h at speed n and opening y."""
    return brentq(lambda q: francis.per_unit_head_torque(runner, q, n, y)[0] - h, -3.0, 3.0)


def test_rated_point_is_the_unit_of_fit5(runner):
    values = parameter_values("fit5")
    assert (runner.H_r, runner.Q_r) == (values["H_r"], values["Q_r"])
    assert (runner.omega_r, runner.M_r) == (values["omega_r"], values["M_gB"])
    h, m = francis.per_unit_head_torque(runner, 1.0, 1.0, 1.0)
    assert h == pytest.approx(1.0, abs=1e-14)
    assert m == pytest.approx(1.0, abs=1e-14)
    # the efficiency the catalogue states for H_r, Q_r (15 MW at 92 %)
    eta = francis.efficiency(runner, runner.Q_r, runner.omega_r, 1.0)
    power = values["M_gB"] * values["omega_r"]
    assert eta == pytest.approx(power / (1000.0 * 9.81 * values["Q_r"] * values["H_r"]), rel=1e-12)
    assert 0.91 < eta < 0.93
    # shockless entry and swirl-free exit at the rated point; the wall friction ~ Q^2 moves
    # the best efficiency to a somewhat smaller opening, as for most units' rated points
    openings = [0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2]
    etas = [
        francis.efficiency(runner, flow_at_head(runner, 1.0, y) * runner.Q_r, runner.omega_r, y)
        for y in openings
    ]
    assert 0.7 <= openings[int(np.argmax(etas))] < 1.0
    assert max(etas) - eta < 0.01


def test_affinity_laws_hold_in_all_four_quadrants(runner):
    rng = np.random.default_rng(2)
    for q, n, y, lam in rng.uniform([-2, -2, 0.02, 0.1], [2, 2, 1.3, 3.0], size=(200, 4)):
        h, m = francis.per_unit_head_torque(runner, q, n, y)
        h2, m2 = francis.per_unit_head_torque(runner, lam * q, lam * n, y)
        assert h2 == pytest.approx(lam * lam * h, rel=1e-11, abs=1e-12)
        assert m2 == pytest.approx(lam * lam * m, rel=1e-11, abs=1e-12)


@pytest.mark.parametrize("n", [-1.3, -0.4, 0.6, 1.0, 1.8])
def test_zero_flow_is_the_forced_vortex_with_disc_friction(runner, n):
    omega = n * runner.omega_r
    for y in (0.05, 1.0):
        head, torque = francis.runner_head_torque(runner, 0.0, omega, y)
        u1, u2 = omega * runner.r1, omega * runner.r2
        assert head == pytest.approx((u1 * u1 - u2 * u2) / (2 * francis.GRAVITY), rel=1e-12)
        assert torque == pytest.approx(-runner.k_d * omega * abs(omega), rel=1e-12)
        # continuous through zero flow: the two velocity triangles meet there
        for dq in (1e-7, -1e-7):
            head2, torque2 = francis.runner_head_torque(runner, dq * runner.Q_r, omega, y)
            assert abs(head2 - head) < 1e-4 * runner.H_r
            assert abs(torque2 - torque) < 1e-4 * runner.M_r


def test_no_energy_from_nowhere(runner):
    """Hydraulic power in minus Euler shaft power out is the dissipation, >= 0 everywhere."""
    rho, g = francis.WATER_DENSITY, francis.GRAVITY
    scale = rho * g * runner.Q_r * runner.H_r
    for y in (0.02, 0.3, 1.0, 1.2):
        for theta in np.linspace(-math.pi, math.pi, 721):
            Q, omega = math.sin(theta) * runner.Q_r, math.cos(theta) * runner.omega_r
            H, T = francis.runner_head_torque(runner, Q, omega, y)
            euler = T + runner.k_d * omega * abs(omega)
            assert rho * g * Q * H - omega * euler >= -1e-14 * scale


def test_runaway_and_locked_rotor_of_a_medium_speed_francis(runner):
    n_q = 60 * runner.omega_r / (2 * math.pi) * math.sqrt(runner.Q_r) / runner.H_r**0.75
    assert 40 < n_q < 55  # medium specific speed
    torque = lambda n: francis.per_unit_head_torque(runner, flow_at_head(runner, n, 1.0), n, 1.0)[1]  # noqa: E731
    runaway = brentq(torque, 1.0, 3.0)
    assert 1.6 < runaway < 2.0
    assert 1.5 < torque(0.0) < 2.5  # the starting torque of a Francis runner
    assert torque(-0.5) > torque(0.0)  # reverse speed brakes harder
    # at rated head the flow falls with the speed (a Francis below n_q ~ 60)
    assert (
        flow_at_head(runner, 1.5, 1.0)
        < flow_at_head(runner, 1.0, 1.0)
        < flow_at_head(runner, 0.5, 1.0)
    )


def test_guide_vanes_are_a_nozzle_at_small_openings(runner):
    openings = [0.005, 0.01, 0.02, 0.04]
    per_opening = [flow_at_head(runner, 1.0, y) / y for y in openings]
    assert np.all(np.diff([flow_at_head(runner, 1.0, y) for y in (0.05, 0.3, 0.6, 1.0)]) > 0)
    # the flow of a nozzle of throat ~ Y: q/Y stays finite as the vanes close
    assert max(per_opening) / min(per_opening) < 1.2


def test_design_refuses_impossible_runners():
    values = parameter_values("fit5")
    rated = (values["H_r"], values["Q_r"], values["omega_r"], values["M_gB"])
    with pytest.raises(ValueError, match="inlet radius"):
        francis.design_runner(*rated, r1=0.5, b1=0.35, r2=1.0)
    too_much = 1.1 * 1000.0 * 9.81 * values["Q_r"] * values["H_r"] / values["omega_r"]
    with pytest.raises(ValueError, match="no losses left"):
        francis.design_runner(*rated[:3], too_much, r1=2.0, b1=0.35, r2=1.0)
    runner = francis.fit5_runner()
    with pytest.raises(ValueError, match="outside"):
        francis.per_unit_head_torque(runner, 1.0, 1.0, 0.0)


def closure_rises(head_torque, law, T_w: float = 2.0, T_ab: float = 8.0) -> tuple[float, float]:
    """Speed and head rise up to full closure of the unit with the turbine head_torque(q, n, Y)
    after a full load rejection: the rigid column and the speed equation (T_ab dX/dt = M)."""
    from scipy.integrate import solve_ivp

    from hydrocosim.fmus.physics.governor import ClosureLaw

    closure = ClosureLaw.from_points(law)

    def rhs(t, s):
        h, m = head_torque(s[1], s[0], max(closure.opening(t), 1e-6))
        return [m / T_ab, (1.0 - h) / T_w]

    state, start, speed, head = [1.0, 1.0], 0.0, 0.0, 0.0
    for stop in closure.times[1:]:
        sol = solve_ivp(
            rhs, (start, stop), state, method="Radau", rtol=1e-9, atol=1e-11, dense_output=True
        )
        for t in np.linspace(start, stop, round((stop - start) / 0.005) + 1)[:-1]:
            x, q = sol.sol(t)
            speed = max(speed, x)
            head = max(head, head_torque(q, x, closure.opening(t))[0])
        state, start = list(sol.y[:, -1]), stop
    return speed - 1.0, head - 1.0


@pytest.mark.parametrize(
    "law",
    [
        [(0, 1), (4, 0.7), (20, 0)],
        pytest.param([(0, 1), (16, 0.3), (20, 0)], marks=pytest.mark.slow),
        pytest.param([(0, 1), (3, 0.7), (5, 0.8), (15, 0)], marks=pytest.mark.slow),
    ],
    ids=["1.1", "2.1", "3.1"],
)
def test_table_reproduces_the_runners_closures(runner, law):
    """The characteristic turbine on the shipped table against the runner itself, in the
    closure laws: the speed and head rises to 0.05 %."""
    from characteristic_support import FRANCIS_TABLE

    from hydrocosim.fmus.physics import characteristic as ch
    from hydrocosim.fmus.physics import suter_file

    table = suter_file.read_table(FRANCIS_TABLE)
    direct = closure_rises(lambda q, n, y: francis.per_unit_head_torque(runner, q, n, y), law)
    tabled = closure_rises(
        lambda q, n, y: (
            ch.characteristic_head(table, q, n, y),
            ch.characteristic_torque(table, q, n, y),
        ),
        law,
    )
    assert tabled == pytest.approx(direct, rel=5e-4)
