"""The three FMUs: model descriptions, fmpy validation, and each FMU alone (fmpy.simulate_fmu)
against the physics integrated by an independent solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from hydrocosim.fmus.interface import FORMULATION, GOVERNOR_MODE
from hydrocosim.fmus.physics import penstock, turbine
from hydrocosim.fmus.physics.governor import ClosureLaw
from hydrocosim.fmus.physics.initial_state import rated_shaft_state
from hydrocosim.fmus.physics.parameters import catalogue, parameter_values
from hydrocosim.fmus.physics.shafting import ShaftingModel, ShaftingParameters
from hydrocosim.fmus.tables import closure_law_parameters

CONTRACT = {
    "PenstockTurbine": {
        "speed": ("input", "pu"),
        "opening": ("input", "pu"),
        "torque": ("output", "pu"),
        "flow": ("output", "pu"),
        "head": ("output", "pu"),
    },
    "GovernorServo": {
        "speed": ("input", "pu"),
        "angular_acceleration": ("input", "1/s"),
        "opening": ("output", "pu"),
    },
    "Shafting": {
        "torque": ("input", "pu"),
        "load_torque": ("input", "pu"),
        "flow": ("input", "pu"),
        "head": ("input", "pu"),
        "speed": ("output", "pu"),
        "angular_acceleration": ("output", "1/s"),
        "omega": ("output", "rad/s"),
        "x1": ("output", "m"),
        "y1": ("output", "m"),
        "x2": ("output", "m"),
        "y2": ("output", "m"),
    },
}

PAPER = turbine.SurfaceCluster.paper()


@pytest.mark.parametrize("block", list(CONTRACT))
def test_fmu_validates_and_declares_the_contract(built_fmus, block):
    assert validate_fmu(str(built_fmus[block])) == []
    md = read_model_description(str(built_fmus[block]))
    assert md.modelName == block
    assert md.coSimulation is not None
    variables = {v.name: v for v in md.modelVariables}
    units = {u.name for u in md.unitDefinitions}
    for name, (causality, unit) in CONTRACT[block].items():
        v = variables[name]
        assert (v.causality, v.unit) == (causality, unit), name
        assert v.description
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in units, v.name
    # every catalogue parameter of the block is an FMU parameter with its unit
    for p in catalogue().values():
        if p.block == block:
            assert variables[p.name].causality == "parameter"
            assert variables[p.name].unit == p.unit
            assert float(variables[p.name].start) == p.value
    formulation = variables["formulation"]  # a choice: an Integer every tool sets
    assert (formulation.type, formulation.min, formulation.max) == ("Integer", "1", "2")
    assert formulation.description.startswith("Formulation: 1 deviation")
    assert not [v.name for v in md.modelVariables if v.type == "String"]  # no String at all
    assert variables["substep"].unit == "s"


def test_python_module_names_are_unique_across_fmus(built_fmus):
    import zipfile

    modules = []
    for path in built_fmus.values():
        with zipfile.ZipFile(path) as zf:
            modules.append(zf.read("resources/slavemodule.txt").decode().strip())
    assert len(set(modules)) == len(built_fmus) == 4  # the three blocks and the elastic one


def _inputs(names, values, stop):
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    return np.array([(0.0, *values), (stop, *values)], dtype=dtype)


def test_penstock_turbine_alone_matches_independent_solution(built_fmus):
    x, y, T_w = 0.02, -0.03, 0.8
    res = simulate_fmu(
        str(built_fmus["PenstockTurbine"]),
        stop_time=3.0,
        step_size=0.01,
        output_interval=0.01,
        input=_inputs(["speed", "opening"], [x, y], 3.0),
        start_values={"T_w": T_w},
        output=["torque", "flow", "head"],
    )

    def rhs(_t, s):
        h = turbine.turbine_head(PAPER, s[0], x, y, "deviation")
        return [penstock.flow_derivative(h, T_w, "deviation")]

    sol = solve_ivp(rhs, (0.0, 3.0), [0.0], rtol=1e-12, atol=1e-14, dense_output=True)
    q = sol.sol(res["time"])[0]
    h = np.array([turbine.turbine_head(PAPER, qi, x, y, "deviation") for qi in q])
    m = np.array([turbine.turbine_torque(PAPER, x, y, hi, 0.0, "deviation") for hi in h])
    np.testing.assert_allclose(res["flow"], q, atol=1e-9)
    np.testing.assert_allclose(res["head"], h, atol=1e-8)
    np.testing.assert_allclose(res["torque"], m, atol=1e-8)
    assert abs(res["flow"][-1] - q[0]) > 1e-3  # the flow did move


def test_penstock_turbine_region_switch_keeps_torque_continuous(built_fmus):
    """Opening ramp from 1 to 0.5 (per-unit): crosses 0.85 and 0.6 between communication points;
    the torque has no jump bigger than the ramp itself produces."""
    signal = np.array(
        [(0.0, 1.0, 1.0), (2.0, 1.05, 0.5)],
        dtype=[("time", np.float64), ("speed", np.float64), ("opening", np.float64)],
    )
    res = simulate_fmu(
        str(built_fmus["PenstockTurbine"]),
        stop_time=2.0,
        step_size=0.001,
        output_interval=0.001,
        input=signal,
        start_values={"formulation": FORMULATION.value("per-unit"), "T_w": 2.0},
        output=["torque"],
    )
    jumps = np.abs(np.diff(res["torque"]))
    assert jumps.max() < 5 * np.median(jumps)


def test_governor_pid_alone_matches_analytic_solution(built_fmus):
    x, a = 0.01, 0.002
    kp, ki, kd, Ty = 3.0, 2.75, 3.0, 0.02
    res = simulate_fmu(
        str(built_fmus["GovernorServo"]),
        stop_time=1.0,
        step_size=0.01,
        output_interval=0.01,
        input=_inputs(["speed", "angular_acceleration"], [x, a], 1.0),
        output=["opening"],
    )
    t = res["time"]
    # z = x t, u = u0 + u1 t, y' = (u - y)/Ty, y(0) = 0
    u0, u1 = -kp * x - kd * a, -ki * x
    y = u0 + u1 * (t - Ty) + (-u0 + u1 * Ty) * np.exp(-t / Ty)
    np.testing.assert_allclose(res["opening"], y, atol=1e-8)


def test_governor_law_alone_follows_the_closure_law(built_fmus):
    res = simulate_fmu(
        str(built_fmus["GovernorServo"]),
        stop_time=25.0,
        step_size=0.5,
        output_interval=0.5,
        start_values={
            "mode": GOVERNOR_MODE.value("law"),
            "formulation": FORMULATION.value("per-unit"),
            **closure_law_parameters(ClosureLaw.from_points([(0, 1), (4, 0.6), (20, 0)])),
        },
        output=["opening"],
    )
    expected = np.interp(res["time"], [0, 4, 20, 25], [1, 0.6, 0, 0])
    np.testing.assert_allclose(res["opening"], expected, atol=1e-12)


def test_shafting_alone_matches_independent_solution(built_fmus):
    torque = 0.01
    res = simulate_fmu(
        str(built_fmus["Shafting"]),
        stop_time=2.0,
        step_size=0.01,
        output_interval=0.01,
        input=_inputs(["torque", "load_torque", "flow", "head"], [torque, 0.0, 0.0, 0.0], 2.0),
        output=["speed", "angular_acceleration", "omega", "x1", "y1", "x2", "y2"],
    )
    params = ShaftingParameters.from_mapping(parameter_values("table1"))
    model = ShaftingModel(params, "deviation")
    s0 = rated_shaft_state(params, "deviation")
    sol = solve_ivp(
        lambda _t, s: model.derivatives(s, torque, 0.0, 1.0, 1.0),
        (0.0, 2.0),
        s0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-14,
        dense_output=True,
    )
    ref = sol.sol(res["time"])
    np.testing.assert_allclose(res["speed"], ref[0], atol=1e-9)
    np.testing.assert_allclose(res["x1"], ref[2], atol=1e-9)
    np.testing.assert_allclose(res["y1"], ref[3], atol=1e-9)
    np.testing.assert_allclose(res["x2"], ref[2] + model.r * np.cos(ref[1]), atol=1e-9)
    np.testing.assert_allclose(res["omega"], params.omega_r * (1 + ref[0]), atol=1e-8)
    # T_ab dx/dt = m_t - m_g (+ the lateral reaction, 1e-4 of it): the speed ramps
    assert res["angular_acceleration"][-1] == pytest.approx(torque / params.T_ab, rel=2e-2)
    assert res["speed"][-1] == pytest.approx(2.0 * torque / params.T_ab, rel=1e-2)
    assert math.isclose(np.abs(res["x1"]).max(), 0.205e-3, rel_tol=0.02)
