"""The ElasticPenstockTurbineModel block: the rigid block's interface, rated steady state, the
rigid limit at the same T_w, the region-switch offset shared with the rigid block, steps that
are not multiples of the MOC step, parameter checks and the surge-tank stop."""

from __future__ import annotations

import itertools
import math

import pytest
from elastic_support import observed_orders
from scipy.integrate import solve_ivp

from hydrocosim.fmus.physics import turbine
from hydrocosim.fmus.physics.blocks import PenstockTurbineModel, TorqueRegionState
from hydrocosim.fmus.physics.elastic import (
    PARAMETER_NAMES,
    ElasticPenstockParameters,
    ElasticPenstockTurbineModel,
)
from hydrocosim.fmus.physics.governor import ClosureLaw
from hydrocosim.fmus.physics.parameters import catalogue, parameter_values
from hydrocosim.fmus.physics.surge_tank import SurgeTankLevelError

PAPER = turbine.SurfaceCluster.paper()
CASE_11 = ClosureLaw.from_points([(0.0, 1.0), (4.0, 0.7), (20.0, 0.0)])
CASE_13 = ClosureLaw.from_points([(0.0, 1.0), (4.0, 0.5), (20.0, 0.0)])


def fit5(**changes: float) -> dict[str, float]:
    values = parameter_values("fit5-elastic")
    values.update(changes)
    return values


def model(formulation: str = "per-unit", surge_tank: bool = False, **changes: float):
    params = ElasticPenstockParameters.from_mapping(fit5(**changes), surge_tank)
    return ElasticPenstockTurbineModel(params, PAPER, formulation)


def test_interface_is_the_rigid_blocks():
    rigid = PenstockTurbineModel(2.0, PAPER, "per-unit")
    elastic = model()
    assert isinstance(elastic, TorqueRegionState) and isinstance(rigid, TorqueRegionState)
    for name in ("outputs", "step", "head", "update_region", "flow", "offset", "formulation"):
        assert hasattr(elastic, name), name
    assert elastic.outputs(1.0, 1.0) == pytest.approx(rigid.outputs(1.0, 1.0), abs=1e-12)


def test_catalogue_geometry_matches_the_water_starting_time():
    for set_name, T_w, length in (("table1-elastic", 0.8, 120.0), ("fit5-elastic", 2.0, 300.0)):
        p = ElasticPenstockParameters.from_mapping(parameter_values(set_name))
        assert (p.T_w, p.L_p) == (T_w, length)
        assert p.L_p * p.Q_r / (9.81 * p.area * p.H_r) == pytest.approx(T_w, rel=1e-12)
        assert p.diameter == pytest.approx(3.0, abs=0.01)
        assert p.time_step == pytest.approx(0.01, rel=1e-12)
    # the fit5 set carries the same geometry, so --waterway elastic on fit5 files is consistent
    assert parameter_values("fit5")["L_p"] == parameter_values("fit5-elastic")["L_p"]
    cat = catalogue()
    for name in PARAMETER_NAMES:
        entry = cat[name]
        assert entry.block == "ElasticPenstockTurbine" and entry.source == "assumed"


@pytest.mark.parametrize("surge_tank", [False, True])
@pytest.mark.parametrize(("formulation", "rated"), [("deviation", 0.0), ("per-unit", 1.0)])
def test_rated_state_is_steady(formulation, rated, surge_tank):
    m = model(formulation, surge_tank)
    for _ in range(500):  # 5 s in steps of 10 ms
        m.step(rated, rated, 0.01)
    torque, flow, head = m.outputs(rated, rated)
    assert (torque, flow, head) == (
        pytest.approx(rated, abs=1e-12),
        pytest.approx(rated, abs=1e-12),
        pytest.approx(rated, abs=1e-12),
    )
    assert m.tank_level == pytest.approx(m.params.reservoir_level - m.params.tunnel_loss * 27.7**2)


def _rigid_reference(law: ClosureLaw, end: float):
    rigid = PenstockTurbineModel(2.0, PAPER, "per-unit")
    sol = solve_ivp(
        lambda t, y: [rigid.flow_derivative(y[0], 1.0, law.opening(t))],
        (0.0, end),
        [1.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-13,
        max_step=0.01,
        dense_output=True,
    )
    return lambda t: turbine.turbine_head(
        PAPER, float(sol.sol(t)[0]), 1.0, law.opening(t), "per-unit"
    )


def _limit_error(a: float, law: ClosureLaw, reference, end: float, inputs_at_end: bool) -> float:
    m = model(a_p=a, f_p=0.0, N_p=8)
    dt, err, rise = m.dt, 0.0, 0.0
    for k in range(round(end / dt)):
        t0, t1 = k * dt, (k + 1) * dt
        m.step(1.0, law.opening(t1 if inputs_at_end else t0), dt)
        head = m.outputs(1.0, law.opening(t1))[2]
        err, rise = max(err, abs(head - reference(t1))), max(rise, reference(t1) - 1.0)
    return err / rise


def test_same_T_w_with_a_to_infinity_gives_the_rigid_result():
    """Case 1.1 at constant speed, frictionless penstock, T_w = 2 s: the elastic head history
    tends to the rigid one at second order in 1/a (observed 1.76, 1.86, 1.93, 1.96 for a = 1200
    ... 19200 m/s) with the opening at each MOC level; with the opening held from the start of
    each step (as a master holds its inputs) the lag of one step adds a first-order term
    (observed 1.07, 0.99, 0.93, 0.96)."""
    end = 12.0
    reference = _rigid_reference(CASE_11, end)
    speeds = [1200.0, 2400.0, 4800.0, 9600.0, 19200.0]
    exact = [_limit_error(a, CASE_11, reference, end, True) for a in speeds]
    assert all(b < a for a, b in itertools.pairwise(exact))
    assert 1.8 < observed_orders(exact)[-1] < 2.2
    assert exact[-1] < 1e-3
    held = [_limit_error(a, CASE_11, reference, end, False) for a in speeds[::2]]
    assert all(0.7 < o < 1.3 for o in observed_orders(held, ratio=4.0))


def test_region_switch_offset_is_that_of_the_rigid_block():
    """Case 1.3 crosses the limits 0.85 and 0.6: the elastic and the rigid block, given the same
    inputs, shift the torque offset D identically (one implementation, TorqueRegionState)."""
    rigid, elastic = PenstockTurbineModel(2.0, PAPER, "per-unit"), model()
    offsets = set()
    for k in range(1500):
        t, speed = 0.01 * k, 1.0 + 0.02 * k * 0.01
        y = CASE_13.opening(t)
        for m in (rigid, elastic):
            m.outputs(speed, y)
            m.step(speed, y, 0.01, 0.005)
        assert elastic.offset == rigid.offset
        offsets.add(elastic.offset)
    assert len(offsets) == 3  # D = 0, then two switches


def test_torque_is_continuous_through_the_region_switches():
    elastic = model()
    last, jumps = None, []
    for k in range(1500):
        y = CASE_13.opening(0.01 * k)
        torque = elastic.outputs(1.0, y)[0]
        if last is not None:
            jumps.append(abs(torque - last))
        last = torque
        elastic.step(1.0, y, 0.01)
    # the largest change per 10 ms is that of the closure itself (no jump of c(y) at 0.85, 0.6)
    assert max(jumps) < 0.02


def test_communication_steps_need_not_be_multiples_of_the_moc_step():
    """MOC step 10 ms, communication steps of 3 ms: levels advance at whole MOC steps, outputs in
    between interpolate the incoming characteristic, and the history stays close to steps of
    1 ms (both hold the opening over their own step)."""

    def history(h: float) -> list[float]:
        m, out = model(), []
        for k in range(round(6.0 / h)):
            y = CASE_11.opening(k * h)
            m.step(1.0, y, h)
            if abs((k + 1) * h / 0.03 - round((k + 1) * h / 0.03)) < 1e-9:
                out.append(m.outputs(1.0, CASE_11.opening((k + 1) * h))[2])
        assert m.level_index == math.floor(6.0 / 0.01 + 1e-9)
        return out

    coarse, fine = history(0.003), history(0.001)
    assert len(coarse) == len(fine) == 200
    rise = max(fine) - 1.0
    assert max(abs(a - b) for a, b in zip(coarse, fine, strict=True)) < 0.01 * rise


def test_parameters_are_checked_with_one_line_errors():
    with pytest.raises(ValueError, match=r"whole number >= 1, got 2\.5"):
        ElasticPenstockParameters.from_mapping(fit5(N_p=2.5))
    with pytest.raises(ValueError, match="Courant number"):
        ElasticPenstockParameters.from_mapping(fit5(), moc_step=0.012)
    with pytest.raises(ValueError, match="T_w must be > 0 s"):
        ElasticPenstockParameters.from_mapping(fit5(T_w=0.0))
    with pytest.raises(ValueError, match=r"rated tank level .* z_max = 55 m"):
        ElasticPenstockParameters.from_mapping(fit5(z_max=55.0), surge_tank=True)
    # without a surge tank the tank's geometry is not used, hence not checked
    ElasticPenstockParameters.from_mapping(fit5(z_max=55.0))


def test_surge_tank_overflow_stops_the_block_with_time_and_level():
    m = model(surge_tank=True, A_s=20.0, z_max=63.0)
    with pytest.raises(SurgeTankLevelError, match=r"overflows at t = [0-9.]+ s: level z = 63\.0"):
        for k in range(3000):
            m.step(1.0, CASE_11.opening(0.01 * k), 0.01)
    assert m.tank_level <= 63.0  # the state stays that of the last good level
