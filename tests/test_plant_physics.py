"""The physics of a plant (docs/plant.md): the Waterway (rigid and elastic tunnel, surge tank,
manifold), the penstocks' inlet head, and the monolithic plant."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from hydrocosim.fmus.physics import penstock, surge_tank, turbine
from hydrocosim.fmus.physics.coupled import CoupledSystem, integrate_monolithic
from hydrocosim.fmus.physics.elastic import ElasticPenstockParameters, ElasticPenstockTurbineModel
from hydrocosim.fmus.physics.governor import ClosureLaw
from hydrocosim.fmus.physics.parameters import parameter_values
from hydrocosim.fmus.physics.plant import PlantSystem
from hydrocosim.fmus.physics.waterway import (
    PARAMETER_NAMES,
    WaterwayModel,
    WaterwayParameters,
    manifold_outflow,
)

FIT5 = parameter_values("fit5")
VALUES = {n: FIT5[n] for n in PARAMETER_NAMES}
CASE_11 = ClosureLaw.from_points([(0.0, 1.0), (4.0, 0.7), (20.0, 0.0)])


def waterway(outlets=1, tank=True, elastic=False, formulation="per-unit", **values):
    params = WaterwayParameters.from_mapping({**VALUES, **values}, outlets, tank, elastic)
    return WaterwayModel(params, formulation)


def run(model, flows, dt, n, substep=0.005):
    """``n`` steps of ``dt`` with the flows held; the tank levels after each step."""
    levels = []
    for k in range(n):
        model.time = k * dt
        model.step(flows, dt, substep)
        levels.append(model.tank.level)
    return np.array(levels)


# -- penstock inlet head ------------------------------------------------------------------


def test_inlet_head_of_a_reservoir_is_the_papers_penstock_to_the_bit():
    """T_w dq/dt = h_in - h with h_in = 1 (per unit): -h/T_w and -(H - 1)/T_w exactly, for
    heads of every sign and size (an unconnected unit is today's block)."""
    rng = random.Random(3)
    for _ in range(20000):
        head = rng.uniform(-3.0, 3.0) * 10.0 ** rng.randint(-18, 1)
        T_w = rng.uniform(0.1, 5.0)
        assert penstock.flow_derivative(head, T_w, "deviation") == -head / T_w
        assert penstock.flow_derivative(head, T_w, "per-unit") == -(head - 1.0) / T_w
        for formulation in ("deviation", "per-unit"):
            default = penstock.flow_derivative(head, T_w, formulation)
            given = penstock.flow_derivative(head, T_w, formulation, 1.0)
            assert math.copysign(1.0, default) == math.copysign(1.0, given) and default == given


def test_a_higher_inlet_head_accelerates_the_column():
    """T_w dQ/dt = H_in - H: the same in both formulations for the same physical state."""
    for h_in in (0.97, 1.0, 1.05):
        dev = penstock.flow_derivative(0.02, 2.0, "deviation", h_in)
        pu = penstock.flow_derivative(1.02, 2.0, "per-unit", h_in)
        assert dev == pytest.approx(pu, abs=1e-15) == pytest.approx((h_in - 1.02) / 2.0)


def test_elastic_penstock_inlet_head_of_one_is_its_reservoir():
    values = parameter_values("fit5-elastic")
    params = ElasticPenstockParameters.from_mapping(values)
    runner = turbine.SurfaceCluster.from_mapping(values)
    model = ElasticPenstockTurbineModel(params, runner, "per-unit")
    assert model.upstream_level(1.0) == params.reservoir_level
    assert model.upstream_level() == params.reservoir_level
    # a manifold head 2 % above rated: the inlet node answers at once, the turbine after L/a
    assert model.inlet_flow == pytest.approx(1.0, abs=1e-12)
    model.step(1.0, 1.0, 0.05, inlet_head=1.02)
    assert model.inlet_flow > 1.0 + 1e-4
    assert model.outputs(1.0, 1.0)[1] == pytest.approx(1.0, abs=1e-12)  # wave not yet there


# -- Waterway ------------------------------------------------------------------------------


@pytest.mark.parametrize("elastic", [False, True])
@pytest.mark.parametrize("outlets", [1, 3])
def test_rated_point_is_steady(outlets, elastic):
    model = waterway(outlets, elastic=elastic, k_s=1.7e-3)
    rated = [1.0] * 8
    out = model.outputs(rated)
    assert out.manifold_head == pytest.approx(1.0, abs=1e-14)
    assert out.tank_level == pytest.approx(VALUES["H_r"], abs=1e-12)
    assert out.tunnel_flow == pytest.approx(outlets * VALUES["Q_r"], rel=1e-14)
    run(model, rated, 0.01, 100)
    out = model.outputs(rated)
    assert abs(out.tank_level - VALUES["H_r"]) < 1e-10 and abs(out.tank_flow) < 1e-10


def test_only_the_outlets_count_and_flows_are_per_unit_of_the_formulation():
    q_r = VALUES["Q_r"]
    assert manifold_outflow([1.0, 0.5, 9.0], q_r, 2, "per-unit") == q_r + 0.5 * q_r
    assert manifold_outflow([0.0, -0.5, 9.0], q_r, 2, "deviation") == q_r + 0.5 * q_r
    dev = waterway(2, formulation="deviation").outputs([0.0, -0.5, 7.0])
    pu = waterway(2).outputs([1.0, 0.5, 7.0])
    assert dev == pu


@pytest.mark.parametrize("elastic", [False, True])
def test_junction_conserves_mass_and_the_throttle_loses_its_head(elastic):
    """Q_t = Q_s + Q_out and H_m - z = k_s Q_s|Q_s| after a load change, at every step."""
    model = waterway(2, elastic=elastic, k_s=1.7e-3)
    flows = [0.6, 0.9]
    for k in range(200):
        model.time = 0.01 * k
        model.step(flows, 0.01, 0.005)
        out = model.outputs(flows)
        assert out.tunnel_flow == pytest.approx(out.tank_flow + out.outflow, rel=1e-14, abs=1e-12)
        loss = out.manifold_head * VALUES["H_r"] - out.tank_level
        assert loss == pytest.approx(1.7e-3 * out.tank_flow * abs(out.tank_flow), abs=1e-9)
    assert out.tank_flow > 5.0  # the tunnel still carries the old flow: the tank fills


@pytest.mark.parametrize("elastic", [False, True])
def test_small_amplitude_period_of_the_mass_oscillation(elastic):
    """Frictionless tunnel, 2 % flow step: the tank level oscillates with the period
    2 pi sqrt(L_t A_s/(g A_t)) (Chaudhry 2014, Eq. 11.9), within 1 %."""
    model = waterway(1, elastic=elastic, f_t=0.0, N_t=30.0)
    dt = model.params.time_step if elastic else 0.5
    z = run(model, [0.98], dt, int(700.0 / dt), substep=0.5)
    z = z - z.mean()
    ups = [i for i in range(1, len(z)) if z[i - 1] < 0.0 <= z[i]]
    crossings = [(i - 1 + z[i - 1] / (z[i - 1] - z[i])) * dt for i in ups]
    period = float(np.mean(np.diff(crossings)))
    p = model.params
    expected = surge_tank.mass_oscillation_period(p.L_t, p.tunnel_area, p.A_s)
    assert period == pytest.approx(expected, rel=0.01)
    # amplitude Q sqrt(L/(g A_t A_s)) of the step's 2 %
    amplitude = 0.02 * p.Q_r * math.sqrt(p.L_t / (9.81 * p.tunnel_area * p.A_s))
    assert 0.5 * float(np.ptp(z)) == pytest.approx(amplitude, rel=0.03)


def test_elastic_tunnel_tends_to_the_rigid_one_as_the_wave_speed_grows():
    """A 20 % flow drop: the tank level after 60 s, elastic against rigid, converges as the
    tunnel's wave travel time L_t/a_t goes to 0."""
    rigid = run(waterway(1), [0.8], 0.01, 6000)[-1]
    errors = []
    for a in (500.0, 1000.0, 2000.0):
        n = round(3000.0 / (a * 0.01))  # MOC step 10 ms
        elastic = run(waterway(1, elastic=True, a_t=a, N_t=float(n)), [0.8], 0.01, 6000)[-1]
        errors.append(abs(elastic - rigid))
    assert errors[0] > errors[1] > errors[2] and errors[2] < 0.02 * abs(rigid - VALUES["H_r"])


def test_elastic_tunnel_without_a_tank_answers_with_joukowsky():
    """Without a tank the manifold head jumps by B_t dQ when the outflow drops by dQ, holds
    until the reflection from the reservoir returns after 2 L_t/a_t = 6 s, then swings to the
    other side (period 4 L_t/a_t)."""
    model = waterway(1, tank=False, elastic=True)
    p = model.params
    before = model.outputs([1.0]).manifold_head * p.H_r
    rise = model.outputs([0.9]).manifold_head * p.H_r - before
    assert rise == pytest.approx(0.1 * p.Q_r * p.impedance, rel=1e-12)
    run(model, [0.9], 0.01, 300)  # 3 s: the wave is on its way to the reservoir
    assert model.outputs([0.9]).manifold_head * p.H_r - before == pytest.approx(rise, rel=0.01)
    for k in range(300, 900):  # to 9 s: the reflection came back
        model.time = 0.01 * k
        model.step([0.9], 0.01, 0.005)
    # friction (line packing) takes a few per cent off the reflected wave
    assert model.outputs([0.9]).manifold_head * p.H_r - before == pytest.approx(-rise, rel=0.05)


def test_level_limits_end_the_model_range():
    model = waterway(1, A_s=20.0, z_max=63.0)
    with pytest.raises(surge_tank.SurgeTankLevelError, match=r"overflows at t = .*z_max = 63 m"):
        run(model, [0.0], 0.01, 2000)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"outlets": 9}, "outlets must be a whole number in [1, 8]"),
        ({"outlets": 1.5}, "outlets must be a whole number"),
        ({"tank": False}, "a rigid tunnel needs the surge tank"),
        ({"z_max": 59.0}, "the rated tank level 60 m must lie between"),
        ({"N_t": 2.5}, "number of reaches N_t must be a whole number"),
    ],
)
def test_bad_parameters_are_refused_in_one_line(change, words):
    outlets, tank = change.pop("outlets", 1), change.pop("tank", True)
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]")):
        WaterwayParameters.from_mapping({**VALUES, **change}, outlets, tank, False)


# -- monolithic plant ----------------------------------------------------------------------


def law_unit(values=FIT5):
    return CoupledSystem(values, "per-unit", "law", CASE_11, lambda _t: 0.0)


def pid_unit(values=FIT5):
    return CoupledSystem(values, "per-unit", "pid", None, lambda _t: 1.0)


def test_a_plant_of_one_unit_without_waterway_is_the_unit():
    unit, plant = law_unit(), PlantSystem([law_unit()], ["unit1"])
    s = unit.initial_state()
    assert plant.initial_state() == s
    for t in (0.0, 1.3, 7.0):
        d, out = unit.evaluate(t, s)
        pd_, pout = plant.evaluate(t, s)
        assert pd_ == d and pout == {f"unit1.{k}": v for k, v in out.items()}


def scaled(n):
    """The fit5 tunnel and tank sized for n units by similarity (docs/plant.md)."""
    return {
        **FIT5,
        "D_t": FIT5["D_t"] * math.sqrt(n),
        "f_t": FIT5["f_t"] * math.sqrt(n),
        "A_s": FIT5["A_s"] * n,
        "k_s": 1.7e-3 / n**2,
    }


def test_identical_units_on_a_scaled_waterway_are_the_unit_on_its_own():
    """Monolithic: three units closing by case 1.1 behind the tunnel and tank scaled by 3 give
    the responses of one unit behind the unscaled waterway, to 1e-9 (throttled tank)."""
    one = {**FIT5, "k_s": 1.7e-3}
    single = PlantSystem([law_unit()], ["unit1"], WaterwayParameters.from_mapping(one))
    three = PlantSystem(
        [law_unit() for _ in range(3)],
        ["unit1", "unit2", "unit3"],
        WaterwayParameters.from_mapping(scaled(3), outlets=3),
    )
    times = np.linspace(0.0, 8.0, 41)
    a = integrate_monolithic(single, 8.0).outputs(times)
    b = integrate_monolithic(three, 8.0).outputs(times)
    for name in ("Shafting.speed", "PenstockTurbine.head", "PenstockTurbine.flow"):
        for unit in ("unit1", "unit2", "unit3"):
            np.testing.assert_allclose(b[f"{unit}.{name}"], a[f"unit1.{name}"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(b["Waterway.tank_level"], a["Waterway.tank_level"], atol=1e-9)
    np.testing.assert_allclose(b["Waterway.outflow"], 3.0 * a["Waterway.outflow"], rtol=1e-9)
    assert float(np.ptp(a["Waterway.manifold_head"])) > 1e-3  # the throttle did act


def test_neighbours_of_a_rejected_unit_see_the_tank_rise():
    """Monolithic: one unit closes, its neighbour on PID holds its speed while the manifold
    head rises with the tank; tunnel flow = tank flow + outflow all along."""
    plant = PlantSystem(
        [law_unit(), pid_unit()], ["unit1", "unit2"], WaterwayParameters.from_mapping(FIT5, 2)
    )
    sol = integrate_monolithic(plant, 15.0)
    o = sol.outputs(np.linspace(0.0, 15.0, 151))
    assert o["Waterway.tank_level"][-1] > o["Waterway.tank_level"][0] + 0.5
    assert abs(o["unit2.Shafting.speed"] - 1.0).max() < 1e-3 < o["unit1.Shafting.speed"].max() - 1
    assert o["unit2.PenstockTurbine.head"][-1] > 1.005
    np.testing.assert_allclose(
        o["Waterway.tunnel_flow"], o["Waterway.tank_flow"] + o["Waterway.outflow"], rtol=1e-14
    )
