"""The C kernel of the native FMUs (fmus/native/c/hc_*.c) held to the Python reference of
fmus/physics: each force family, the Lagrange solve, the turbine's regions and torque offset,
the governor's exact step and closure laws, the RK4 steps, the rated-orbit shooting and the
messages of the range errors. The kernel is compiled alone into a test-only shared library and
called through ctypes.

Where no ``hypot`` is involved the C results must be bit-identical (the same operations in the
same order); CPython's ``math.hypot`` is its own and may differ from the C library's in the last
bit, so results through it are compared to a few ulps.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
from dataclasses import astuple, fields

import numpy as np
import pytest
from native_support import OTHER_RUNNER, HcError, HcSurfaceCluster, HcTurbine, compile_kernel

from hydrocosim.fmus import interface
from hydrocosim.fmus.physics import governor as gov
from hydrocosim.fmus.physics import initial_state, penstock, turbine
from hydrocosim.fmus.physics import shaft_forces as sf
from hydrocosim.fmus.physics.blocks import ORBIT_SUBSTEP, PenstockTurbineModel, ShaftingBlock
from hydrocosim.fmus.physics.errors import ModelRangeError
from hydrocosim.fmus.physics.parameters import parameter_values
from hydrocosim.fmus.physics.shafting import ShaftingModel, ShaftingParameters
from hydrocosim.fmus.tables import LAW_POINTS, LOAD_CHANGES, closure_law_of

D = ctypes.c_double
P = ctypes.POINTER(ctypes.c_double)
ULPS = 8 * np.finfo(float).eps  # a few ulps: results that go through hypot


class HcLaw(ctypes.Structure):
    _fields_ = (("n", ctypes.c_int), ("times", D * LAW_POINTS), ("openings", D * LAW_POINTS))


def arr(*values: float):
    return (D * len(values))(*values)


@pytest.fixture(scope="module")
def k(tmp_path_factory):
    lib = compile_kernel(tmp_path_factory.mktemp("kernel"))
    lib.hc_shaft_parameter_names.restype = ctypes.c_char_p
    lib.hc_surface_cluster_names.restype = ctypes.c_char_p
    lib.hc_shaft_size.restype = ctypes.c_size_t
    for name in (
        "hc_head_flow_coefficient",
        "hc_flow_at_rated_head",
        "hc_opening_term_factor",
        "hc_turbine_torque",
        "hc_region_change_offset",
        "hc_flow_derivative",
        "hc_region_limit",
        "hc_region_coefficient",
        "hc_pid_output",
        "hc_law_opening",
        "hc_law_slope",
        "hc_oil_film_sommerfeld",
        "hc_shaft_reaction_torque",
    ):
        getattr(lib, name).restype = D
    return lib


def call(f, *args):
    """Call a kernel function whose float arguments are given as Python floats."""
    return f(*[D(a) if isinstance(a, float) else a for a in args])


def shaft(k, values, formulation):
    """An HcShaft of the kernel for a parameter mapping and formulation."""
    buf = ctypes.create_string_buffer(k.hc_shaft_size())
    names = [f.name for f in fields(ShaftingParameters)]
    k.hc_shaft_init(buf, arr(*(float(values[n]) for n in names)), formulation == "per-unit")
    return buf


SETS = ["table1", "fit5", "table1-literal-d"]


def test_kernel_takes_the_shaft_parameters_in_the_catalogue_order(k):
    names = k.hc_shaft_parameter_names().decode().split()
    assert names == [f.name for f in fields(ShaftingParameters)]
    assert names == interface.parameter_names("Shafting")


# -- force families ----------------------------------------------------------------------------


def random_states(n: int, radius: float = 2.5e-3, seed: int = 1) -> np.ndarray:
    """(theta, omega, x, y, vx, vy, flow, head) spread over and beyond the operating range."""
    rng = np.random.default_rng(seed)
    r = radius * rng.uniform(0.0, 1.0, n) ** 0.5
    phi = rng.uniform(0.0, 2.0 * math.pi, n)
    return np.column_stack(
        [
            rng.uniform(0.0, 2.0 * math.pi, n),
            rng.uniform(0.0, 40.0, n),
            r * np.cos(phi),
            r * np.sin(phi),
            rng.normal(0.0, 5e-3, n),
            rng.normal(0.0, 5e-3, n),
            rng.uniform(0.0, 1.6, n),
            rng.uniform(-0.2, 1.6, n),
        ]
    )


def test_forces_without_hypot_are_bit_identical(k):
    p = ShaftingParameters.from_mapping(parameter_values("table1"))
    out = (D * 2)()
    for theta, omega, x, y, vx, vy, q, h in random_states(300):
        call(k.hc_damping_force, vx, vy, p.c, out)
        assert tuple(out) == sf.damping_force(vx, vy, p.c)
        call(k.hc_hydraulic_imbalance_force, theta, q, p.K_h, out)
        assert tuple(out) == sf.hydraulic_imbalance_force(theta, q, p.K_h)
        call(k.hc_blade_force, q, p.B0, p.C_y, p.C_x, p.alpha_b, out)
        assert tuple(out) == sf.blade_force(q, p.B0, p.C_y, p.C_x, p.alpha_b)
        call(k.hc_pressure_pulsation_force, x, y, theta, h, p.k_w, p.xi, out)
        assert tuple(out) == sf.pressure_pulsation_force(x, y, theta, h, p.k_w, p.xi)
        args = (omega, p.mu, p.R_b, p.L_b, p.h_oil)
        assert call(k.hc_oil_film_sommerfeld, *args) == sf.oil_film_sommerfeld(*args)


def test_forces_through_hypot_agree_to_a_few_ulps(k):
    p = ShaftingParameters.from_mapping(parameter_values("table1"))
    out, coef, err = (D * 2)(), (D * 3)(), HcError()
    kappa = D()
    states = random_states(300)
    for theta, omega, x, y, vx, vy, q, h in states:
        del theta, q
        # the rub is active only beyond the clearance: scale the state out there too
        for s in (1.0, 4.0):
            call(k.hc_rub_force, s * x, s * y, p.k_r, p.f, p.delta, out)
            np.testing.assert_allclose(
                out, sf.rub_force(s * x, s * y, p.k_r, p.f, p.delta), rtol=ULPS, atol=0
            )
        r1 = math.hypot(x, y)
        ump = (p.R, p.L, p.k_j, p.I_j, p.mu0, p.delta0)
        assert call(k.hc_ump_stiffness, r1, *ump, ctypes.byref(kappa), ctypes.byref(err)) == 0
        assert kappa.value == pytest.approx(sf.ump_stiffness(r1, *ump), rel=ULPS)
        sigma = omega * 80.0
        assert call(k.hc_oil_film_force, x, y, vx, vy, sigma, out, ctypes.byref(err)) == 0
        np.testing.assert_allclose(out, sf.oil_film_force(x, y, vx, vy, sigma), rtol=ULPS)
        seal = (p.K0, p.D0, p.tau0, p.n_seal, p.b_seal, p.c_s)
        assert call(k.hc_seal_coefficients, r1, h, *seal, coef, ctypes.byref(err)) == 0
        np.testing.assert_allclose(coef, sf.seal_coefficients(r1, h, *seal), rtol=ULPS)
        force = (p.K0, p.D0, p.m_f, p.tau0, p.n_seal, p.b_seal, p.c_s)
        assert call(k.hc_seal_force, x, y, vx, vy, omega, h, *force, out, ctypes.byref(err)) == 0
        np.testing.assert_allclose(
            out, sf.seal_force(x, y, vx, vy, omega, h, *force), rtol=1e-14, atol=1e-9
        )


def python_message(fn, *args) -> str:
    with pytest.raises(ModelRangeError) as info:
        fn(*args)
    return str(info.value)


def test_range_errors_have_the_python_messages(k):
    p = ShaftingParameters.from_mapping(parameter_values("table1"))
    err, out, coef, kappa = HcError(), (D * 2)(), (D * 3)(), D()
    ump = (p.R, p.L, p.k_j, p.I_j, p.mu0, p.delta0)
    assert call(k.hc_ump_stiffness, 0.0081, *ump, ctypes.byref(kappa), ctypes.byref(err)) == 1
    assert err.message.decode() == python_message(sf.ump_stiffness, 0.0081, *ump)
    assert call(k.hc_oil_film_force, 0.8, 0.7, 0.0, 0.0, 1.0, out, ctypes.byref(err)) == 1
    assert err.message.decode() == python_message(sf.oil_film_force, 0.8, 0.7, 0.0, 0.0, 1.0)
    seal = (p.K0, p.D0, p.tau0, p.n_seal, p.b_seal, p.c_s)
    assert call(k.hc_seal_coefficients, 0.0031, 1.0, *seal, coef, ctypes.byref(err)) == 1
    assert err.message.decode() == python_message(sf.seal_coefficients, 0.0031, 1.0, *seal)
    for runner in (turbine.SurfaceCluster.paper(), OTHER_RUNNER):
        msg = python_message(turbine.turbine_head, runner, 0.0, 0.0, -0.8, "deviation")
        head, c_runner = D(), ctypes.byref(HcSurfaceCluster.of(runner))
        code = call(
            k.hc_turbine_head, c_runner, 0.0, 0.0, -0.8, 0, ctypes.byref(head), ctypes.byref(err)
        )
        assert code == 1
        assert err.message.decode() == msg


# -- Lagrange equations, RK4, checks ------------------------------------------------------------


@pytest.mark.parametrize("set_name", SETS)
@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
def test_lagrange_solve_matches_the_reference(k, set_name, formulation):
    values = parameter_values(set_name)
    model = ShaftingModel(ShaftingParameters.from_mapping(values), formulation)
    m = shaft(k, values, formulation)
    rated = 0.0 if formulation == "deviation" else 1.0
    rng = np.random.default_rng(7)
    acc, der, err = (D * 3)(), (D * 6)(), HcError()
    for theta, _, x, y, vx, vy, q, h in random_states(200, seed=3):
        state = [rated + rng.normal(0, 0.1), theta, x, y, vx, vy]
        torque, load = rated + rng.normal(0, 0.1), rng.normal(0, 0.1)
        ref = model.accelerations(state, torque, load, q, h)
        assert (
            call(
                k.hc_shaft_accelerations, m, arr(*state), torque, load, q, h, acc, ctypes.byref(err)
            )
            == 0
        )
        scale = np.array([1.0, 1e-2, 1e-2]) * max(1.0, np.abs(ref).max())
        np.testing.assert_allclose(acc, ref, rtol=1e-13, atol=1e-14 * scale.max())
        assert (
            call(k.hc_shaft_derivatives, m, arr(*state), torque, load, q, h, der, ctypes.byref(err))
            == 0
        )
        np.testing.assert_allclose(
            der, model.derivatives(state, torque, load, q, h), rtol=1e-13, atol=1e-18
        )
        tau = call(k.hc_shaft_reaction_torque, m, arr(*state), acc[1], acc[2])
        assert tau == pytest.approx(model.reaction_torque(state, acc[1], acc[2]), rel=1e-13)


@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
def test_block_step_matches_shafting_block_step(k, formulation):
    values = parameter_values("fit5", block="Shafting")
    block = ShaftingBlock(values, formulation, True)
    m = shaft(k, values, formulation)
    rated = 0.0 if formulation == "deviation" else 1.0
    state, err = arr(*block.state), HcError()
    np.testing.assert_allclose(list(state), block.state, rtol=0, atol=1e-18)
    inputs = (rated + 0.02, rated - 0.01, rated + 0.1 - 1.0 * (formulation == "per-unit"), 0.05)
    for _ in range(50):
        block.step(*inputs, 0.01, 0.005)
        assert call(k.hc_shaft_step, m, state, *inputs, 0.01, 0.005, ctypes.byref(err)) == 0
    scale = np.array([1.0, 1.0, 1e-4, 1e-4, 1e-3, 1e-3])
    diff = np.abs(np.array(list(state)) - np.array(block.state))
    assert np.all(diff <= 1e-14 * scale), diff
    assert abs(block.state[0] - rated) > 1e-4  # the speed moved


def test_check_state_has_the_python_messages(k):
    values = parameter_values("table1")
    model = ShaftingModel(ShaftingParameters.from_mapping(values), "deviation")
    m = shaft(k, values, "deviation")
    bad = [
        [math.nan, 0.0, 0.0, 0.0, math.inf, 0.0],
        [0.0, 0.0, 0.0031, 0.0, 0.0, 0.0],  # seal clearance
        [0.0, 0.0, 0.0, 0.0082, 0.0, 0.0],  # air gap
    ]
    err = HcError()
    for state in bad:
        with pytest.raises(ArithmeticError) as info:
            model.check_state(state)
        assert k.hc_shaft_check_state(m, arr(*state), ctypes.byref(err)) == 1
        assert err.message.decode() == str(info.value)
    assert k.hc_shaft_check_state(m, arr(0.0, 1.0, 1e-4, 2e-4, 0.0, 0.0), ctypes.byref(err)) == 0


# -- turbine and penstock -----------------------------------------------------------------------


RUNNERS = {"paper": turbine.SurfaceCluster.paper(), "other": OTHER_RUNNER}


@pytest.mark.parametrize("name", list(RUNNERS))
def test_turbine_regions_torque_and_offset_are_bit_identical(k, name):
    runner = RUNNERS[name]
    p = ctypes.byref(HcSurfaceCluster.of(runner))
    rng = np.random.default_rng(5)
    b1, b2 = runner.region_limits
    for y in [b1, b2, np.nextafter(b1, 0), np.nextafter(b2, 1), -0.3, 1.0, math.nan]:
        assert call(k.hc_opening_region, p, float(y)) == turbine.opening_region(runner, float(y))
    for form, pu in (("deviation", 0), ("per-unit", 1)):
        for x, y, q in rng.uniform([-0.5, -0.3, -0.3], [1.8, 1.0, 1.5], (300, 3)):
            x, y, q = float(x), float(y), float(q)
            h, err = D(), HcError()
            code = call(k.hc_turbine_head, p, q, x, y, pu, ctypes.byref(h), ctypes.byref(err))
            assert code == 0
            assert h.value == turbine.turbine_head(runner, q, x, y, form)
            for region in (None, 0, 1, 2):
                ref = turbine.turbine_torque(runner, x, y, h.value, 0.01, form, region)
                c_region = -1 if region is None else region
                assert call(k.hc_turbine_torque, p, x, y, h.value, 0.01, pu, c_region) == ref
            for a in range(3):
                for b in range(3):
                    ref = turbine.region_change_offset(runner, 0.003, x, a, b, form)
                    assert call(k.hc_region_change_offset, p, 0.003, x, a, b, pu) == ref
            ref = penstock.flow_derivative(h.value, 0.8, form)
            assert call(k.hc_flow_derivative, h.value, 0.8, pu) == ref


def test_the_kernel_takes_the_runner_in_the_catalogue_order(k):
    names = k.hc_surface_cluster_names().decode().split()
    assert names == list(turbine.PARAMETER_NAMES)
    assert interface.parameter_names("PenstockTurbine") == ["T_w", *turbine.PARAMETER_NAMES]
    c = HcSurfaceCluster()
    k.hc_surface_cluster_from_values(ctypes.byref(c), arr(*astuple(OTHER_RUNNER)))
    assert astuple(OTHER_RUNNER) == tuple(getattr(c, n) for n in turbine.PARAMETER_NAMES)


BAD_RUNNERS = [
    ({"y_b2": 0.55}, "deviation"),
    ({"y_b1": 0.85}, "per-unit"),
    ({"e_qh1": -0.17}, "deviation"),
    ({"e_qh0": 0.1, "e_qh1": -0.2}, "per-unit"),
    ({"e_qy0": 1.66}, "per-unit"),
    ({"e_qx": -0.2}, "per-unit"),
]


@pytest.mark.parametrize(("change", "formulation"), BAD_RUNNERS)
def test_singular_or_unsteady_runners_are_refused_with_the_python_message(k, change, formulation):
    runner = dataclasses.replace(turbine.SurfaceCluster.paper(), **change)
    problem = runner.problem(formulation)
    assert problem is not None and problem.parameter in str(problem)
    err = HcError()
    pu = int(formulation == "per-unit")
    c_runner = ctypes.byref(HcSurfaceCluster.of(runner))
    code = k.hc_surface_cluster_check(c_runner, pu, ctypes.byref(err))
    assert (code, err.message.decode()) == (2, str(problem))
    # the rated point of the deviation formulation is steady whatever e_qy0 + e_qy1/2 + e_qx
    if "e_qy0" in change or "e_qx" in change:
        assert runner.problem("deviation") is None
        assert k.hc_surface_cluster_check(c_runner, 0, ctypes.byref(err)) == 0


@pytest.mark.parametrize("name", list(RUNNERS))
@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
def test_penstock_turbine_block_with_region_switches_is_bit_identical(k, formulation, name):
    """A random walk of the inputs through all three regions: the offset D (with the speed
    interpolated at each crossing), the outputs and the RK4 flow step agree exactly."""
    runner = RUNNERS[name]
    pu = formulation == "per-unit"
    ref = PenstockTurbineModel(2.0, runner, formulation)
    c, err = HcTurbine(), HcError()
    p = ctypes.byref(HcSurfaceCluster.of(runner))
    assert call(k.hc_turbine_init, ctypes.byref(c), p, 2.0, int(pu), ctypes.byref(err)) == 0
    rng = np.random.default_rng(11)
    opening = 1.0 if pu else 0.0
    speed = 1.0 if pu else 0.0
    out = (D * 3)()
    switched = 0
    for _ in range(400):
        opening = float(np.clip(opening + rng.normal(0, 0.08), 0.05 - (not pu), 1.0))
        speed = float(speed + rng.normal(0, 0.01))
        before = ref.offset
        m_ref = ref.outputs(speed, opening)
        assert (
            call(k.hc_turbine_outputs, ctypes.byref(c), speed, opening, out, ctypes.byref(err)) == 0
        )
        assert tuple(out) == m_ref and c.offset == ref.offset
        switched += ref.offset != before
        ref.step(speed, opening, 0.01, 0.005)
        assert (
            call(k.hc_turbine_step, ctypes.byref(c), speed, opening, 0.01, 0.005, ctypes.byref(err))
            == 0
        )
        assert c.flow == ref.flow
    assert switched > 10  # the walk did cross the region limits


# -- governor -------------------------------------------------------------------------------------


def test_governor_exact_step_and_pid_are_bit_identical(k):
    rng = np.random.default_rng(2)
    out = (D * 2)()
    for z, y, x, a, dt in rng.normal(0, [0.1, 0.1, 0.05, 0.02, 0.0], (200, 5)):
        dt = float(abs(dt) + 0.01)
        args = [float(v) for v in (z, y, x, a)] + [3.0, 2.75, 3.0, 0.02, dt]
        call(k.hc_governor_exact_step, *args, out)
        assert tuple(out) == gov.governor_exact_step(*args)
        pid = [float(v) for v in (x, z, a)] + [3.0, 2.75, 3.0]
        assert call(k.hc_pid_output, *pid) == gov.pid_output(*pid)


LAWS = [
    ((0, 1), (4, 0.7), (20, 0)),
    ((0, 1), (3, 0.7), (5, 0.8), (15, 0)),
    ((2.5, 0.3),),
    ((0, 1), (1, 0.5), (2, 0.25), (30, 0)),
]
BAD_LAWS = [
    ((0, 1), (0, 0.5)),
    ((0, 1), (4, 1.5)),
    ((0, -0.1),),
    ((0, 1), (4, 0.5), (3, 0)),
    ((0, 1), (4, math.nan)),
    (),
]


def _points(points):
    times = (D * LAW_POINTS)(*(float(t) for t, _ in points))
    openings = (D * LAW_POINTS)(*(float(y) for _, y in points))
    return times, openings


def test_closure_laws_from_points_evaluate_as_in_python(k):
    """The law of GovernorServo's arrays: the same points, the same openings and slopes at
    every time; refused with ClosureLaw's own messages."""
    law, err = HcLaw(), HcError()
    for points in LAWS:
        ref = closure_law_of(len(points), *(list(c) for c in zip(*points, strict=True)))
        times, openings = _points(points)
        code = k.hc_law_from_points(
            times, openings, len(points), ctypes.byref(law), ctypes.byref(err)
        )
        assert code == 0
        assert list(law.times[: law.n]) == list(ref.times)
        assert list(law.openings[: law.n]) == list(ref.openings)
        for t in np.concatenate([np.linspace(-1, 32, 331), ref.times]):
            t = float(t)
            assert call(k.hc_law_opening, ctypes.byref(law), t) == ref.opening(t)
            assert call(k.hc_law_slope, ctypes.byref(law), t) == ref.slope(t)
    for points in BAD_LAWS:
        with pytest.raises(ValueError) as info:
            gov.ClosureLaw.from_points(points)
        times, openings = _points(points)
        code = k.hc_law_from_points(
            times, openings, len(points), ctypes.byref(law), ctypes.byref(err)
        )
        assert code == 2
        assert err.message.decode() == str(info.value), points


def test_the_kernel_holds_the_fmus_array_sizes(k):
    """HC_LAW_MAX_POINTS and HC_LOAD_MAX_CHANGES (hc_limits.h, generated from [limits]) are
    the interface's array sizes, and the kernel's law holds that many points."""
    from hydrocosim.fmus.native.generate import limits_header

    assert len(HcLaw().times) == LAW_POINTS == 64
    header = limits_header()
    assert f"#define HC_LAW_MAX_POINTS {LAW_POINTS}\n" in header
    assert f"#define HC_LOAD_MAX_CHANGES {LOAD_CHANGES}\n" in header


# -- rated orbit ------------------------------------------------------------------------------


@pytest.mark.parametrize("set_name", SETS)
def test_orbit_shooting_matches_the_reference(k, set_name):
    values = parameter_values(set_name)
    model = ShaftingModel(ShaftingParameters.from_mapping(values), "deviation")
    m = shaft(k, values, "deviation")
    est = (D * 4)()
    k.hc_shaft_linear_estimate(m, est)
    assert tuple(est) == initial_state.linear_synchronous_estimate(model)  # bit for bit
    rev, err = (D * 4)(), HcError()
    assert k.hc_shaft_one_revolution(m, est, 315, rev, ctypes.byref(err)) == 0
    ref_rev = initial_state._one_revolution(model, tuple(est), 315)
    np.testing.assert_allclose(list(rev), ref_rev, rtol=1e-13, atol=1e-20)
    orbit = (D * 4)()
    assert (
        call(k.hc_shaft_periodic_orbit, m, ORBIT_SUBSTEP, 1e-13, 12, orbit, ctypes.byref(err)) == 0
    )
    ref = initial_state.periodic_orbit(model, ORBIT_SUBSTEP)
    w = values["omega_r"]
    np.testing.assert_allclose(list(orbit), ref, rtol=1e-12, atol=1e-18 * w)
    assert math.hypot(ref[0], ref[1]) > 1e-4  # a real orbit


def test_a_singular_jacobian_is_reported_not_divided(k):
    x = (D * 4)()
    assert k.hc_solve4(arr(*[0.0] * 16), arr(1, 2, 3, 4), x) == 1
    assert all(math.isnan(v) for v in x)
    a = np.random.default_rng(4).normal(size=(4, 4))
    b = np.array([1.0, -2.0, 0.5, 3.0])
    assert k.hc_solve4(arr(*a.ravel()), arr(*b), x) == 0
    np.testing.assert_allclose(list(x), np.linalg.solve(a, b), rtol=1e-13)


def test_start_failure_names_the_seal_clearance_as_python_does(k):
    values = parameter_values("table1", block="Shafting")
    values["c_s"] = 1e-4
    with pytest.raises(ModelRangeError) as info:
        ShaftingBlock(values, "deviation", True)
    ref = ShaftingBlock.start_failure(values, "deviation", info.value)
    m = shaft(k, values, "deviation")
    state, err = (D * 6)(), HcError()
    assert k.hc_shaft_start_state(m, 1, state, ctypes.byref(err)) == 1
    assert err.message.decode() == str(info.value)
    message = ctypes.create_string_buffer(1024)
    names = [f.name for f in fields(ShaftingParameters)]
    k.hc_shaft_start_failure(
        arr(*(values[n] for n in names)), 0, err.message, message, ctypes.sizeof(message)
    )
    assert message.value.decode() == ref
    assert "c_s = 0.0001 m is too small" in ref
