"""The native ElasticPenstockTurbine (fmus/native/c/hc_elastic.c, elastic_penstock_turbine.c)
held to the Python reference (fmus/physics/moc.py, surge_tank.py, elastic.py) and to the
pythonfmu FMU: the kernel through ctypes, bit for bit, over random walks of the inputs (the MOC
nodes, the tunnel and tank, the region offset, the interpolated outputs) with the Python
messages of every refused parameter; the FMU in the C host (empty environment) against the
pythonfmu FMU run by fmpy, FMI 2.0 and 3.0, with an opening step and a closure, to 1e-12; the
surge tank's level-limit stop as a Discard at the same step with the message logged, the host
alive; the FMU state a plain copy."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from native_support import (
    MOC_MAX_REACHES,
    OTHER_RUNNER,
    TANK_PARAMETERS,
    TANK_STATE,
    HcElastic,
    HcError,
    HcSurfaceCluster,
    HcTankParameters,
    HcTankState,
    Protocol,
    compile_kernel,
    run_fmpy,
    run_host,
)

from hydrocosim.fmus import interface
from hydrocosim.fmus.interface import FORMULATION
from hydrocosim.fmus.physics import moc, surge_tank
from hydrocosim.fmus.physics.elastic import (
    PARAMETER_NAMES,
    ElasticPenstockParameters,
    ElasticPenstockTurbineModel,
)
from hydrocosim.fmus.physics.errors import ModelRangeError
from hydrocosim.fmus.physics.parameters import parameter_values
from hydrocosim.fmus.physics.turbine import PARAMETER_NAMES as RUNNER_PARAMETERS
from hydrocosim.fmus.physics.turbine import SurfaceCluster

D = ctypes.c_double
NAMES = ("T_w", *PARAMETER_NAMES)
FIT5 = {n: parameter_values("fit5-elastic")[n] for n in (*NAMES, *RUNNER_PARAMETERS)}
"""The elastic geometry of scenarios/elastic (fit5-elastic: L_p = 300 m, N_p = 25, dt 10 ms)."""
TANKS = {"reservoir": (False, 0.0), "tank": (True, 0.0), "throttled": (True, 1.7e-3)}


@pytest.fixture(scope="module")
def k(tmp_path_factory):
    lib = compile_kernel(tmp_path_factory.mktemp("kernel"))
    lib.hc_elastic_parameter_names.restype = ctypes.c_char_p
    lib.hc_surface_cluster_names.restype = ctypes.c_char_p
    lib.hc_elastic_size.restype = ctypes.c_size_t
    lib.hc_elastic_tank_level.restype = D
    lib.hc_tank_junction_step.restype = D
    lib.hc_load_value.restype = D
    return lib


def arr(*values: float):
    return (D * len(values))(*values)


def c_init(k, values, tank=False, moc_step=0.0, formulation="deviation", start=0.0):
    """(code, message, HcElastic) of hc_elastic_init."""
    m, err = HcElastic(), HcError()
    code = k.hc_elastic_init(
        ctypes.byref(m),
        arr(*(float(values[n]) for n in NAMES)),
        ctypes.byref(HcSurfaceCluster.of(SurfaceCluster.from_mapping(values))),
        int(tank),
        D(moc_step),
        FORMULATION.value(formulation),
        D(start),
        ctypes.byref(err),
    )
    return code, err.message.decode(), m


def python_init(values, tank=False, moc_step=0.0, formulation="deviation", start=0.0):
    """(message or None, model) as the shell builds it (ElasticPenstockTurbineCore._reset)."""
    try:
        params = ElasticPenstockParameters.from_mapping(values, tank, moc_step)
        runner = SurfaceCluster.from_mapping(values)
        return None, ElasticPenstockTurbineModel(params, runner, formulation, start)
    except ValueError as exc:
        return str(exc), None


def test_kernel_takes_the_catalogue_parameters_in_their_order(k):
    names = k.hc_elastic_parameter_names().decode().split()
    assert names == list(NAMES)
    runner = k.hc_surface_cluster_names().decode().split()
    assert runner == list(RUNNER_PARAMETERS)
    assert interface.parameter_names("ElasticPenstockTurbine") == [
        "T_w",
        *RUNNER_PARAMETERS,
        *PARAMETER_NAMES,
    ]
    assert k.hc_elastic_size() == ctypes.sizeof(HcElastic)  # the ctypes mirror is right


BAD = [
    ({"N_p": 2.5}, False, 0.0, "deviation"),
    ({"N_p": 0.0}, False, 0.0, "deviation"),
    ({"T_w": -1.0}, False, 0.0, "deviation"),
    ({"T_w": math.inf}, False, 0.0, "deviation"),
    ({"H_r": 0.0}, False, 0.0, "deviation"),
    ({"Q_r": math.nan}, False, 0.0, "deviation"),
    ({"f_p": -0.1}, False, 0.0, "deviation"),
    ({}, False, -1.0, "deviation"),
    ({}, False, 0.011, "deviation"),  # Courant number 1.1
    ({"L_p": 0.0}, False, 0.0, "deviation"),
    ({"a_p": -5.0}, False, 0.0, "deviation"),
    ({"L_t": 0.0}, True, 0.0, "deviation"),
    ({"D_t": -1.0}, True, 0.0, "deviation"),
    ({"f_t": -1.0}, True, 0.0, "deviation"),
    ({"A_s": 0.0}, True, 0.0, "deviation"),
    ({"k_s": -1.0}, True, 0.0, "deviation"),
    ({"z_max": 55.0}, True, 0.0, "deviation"),  # the rated level lies above it
    ({"z_min": 65.0}, True, 0.0, "deviation"),
    ({"y_b2": 0.5}, False, 0.0, "deviation"),  # the runner: limits out of order
    ({"e_qh1": -0.3}, True, 0.0, "per-unit"),  # e_qh < 0 at full opening
    ({"e_qy0": 1.7}, False, 0.0, "per-unit"),  # an unsteady per-unit rated point
]


@pytest.mark.parametrize(("change", "tank", "moc_step", "formulation"), BAD)
def test_refused_parameters_have_the_python_messages(k, change, tank, moc_step, formulation):
    values = {**FIT5, **change}
    message, _ = python_init(values, tank, moc_step, formulation)
    assert message is not None
    code, c_message, _ = c_init(k, values, tank, moc_step, formulation)
    assert (code, c_message) == (2, message)


def test_more_reaches_than_the_arrays_hold_are_refused_in_one_line(k):
    """The node arrays have room for HC_MOC_MAX_REACHES reaches (the catalogue's maximum of
    N_p), so that the FMU state is a plain copy; more are refused (Python has no limit)."""
    values = {**FIT5, "N_p": float(MOC_MAX_REACHES + 1), "L_p": 300.0 * 401}
    assert python_init(values)[0] is None
    code, message, _ = c_init(k, values)
    assert code == 2 and message == (
        f"number of reaches N_p = {MOC_MAX_REACHES + 1}.0 is more than the native FMU's maximum "
        f"of {MOC_MAX_REACHES} (HC_MOC_MAX_REACHES)"
    )
    edge = {**FIT5, "N_p": float(MOC_MAX_REACHES), "L_p": 300.0 * 400}
    code, _, m = c_init(k, edge)
    _, ref = python_init(edge)
    assert code == 0 and list(m.H[: MOC_MAX_REACHES + 1]) == ref.H.tolist()


def test_boundaries_are_bit_identical(k):
    """The turbine node (closed form), the tank junction (trapezoidal, signed quadratic root)
    and the level check, against moc.py and surge_tank.py."""
    rng = np.random.default_rng(3)
    out, err = (D * 2)(), HcError()
    p = ElasticPenstockParameters.from_mapping(FIT5, True, 0.0)
    for ks in (0.0, 1.7e-3, 0.5):
        tp = surge_tank.SurgeTankParameters(**{**vars(p.tank()), "throttle_loss": ks})
        c_tp = HcTankParameters(*(getattr(tp, n) for n in TANK_PARAMETERS))
        for i in range(200):
            cp, x, y = rng.uniform([20.0, -0.3, -0.4], [120.0, 1.6, 1.2])
            runner = (SurfaceCluster.paper(), OTHER_RUNNER)[i % 2]
            c_runner = HcSurfaceCluster.of(runner)
            for pu, form in ((0, "deviation"), (1, "per-unit")):
                args = (float(cp), p.impedance, float(x), float(y), p.H_r, p.Q_r)
                code = k.hc_moc_turbine_boundary(
                    ctypes.byref(c_runner), *map(D, args), pu, out, ctypes.byref(err)
                )
                assert code == 0 and tuple(out) == moc.turbine_boundary(runner, *args, form)
            state = surge_tank.SurgeTankState(*rng.uniform([0, 50, -20, 50], [40, 70, 20, 70]))
            c_minus = float(rng.uniform(20.0, 120.0))
            new, inflow = surge_tank.tank_junction_step(state, c_minus, p.impedance, 0.01, tp)
            c_new = HcTankState()
            c_inflow = k.hc_tank_junction_step(
                ctypes.byref(HcTankState(*(getattr(state, n) for n in TANK_STATE))),
                D(c_minus),
                D(p.impedance),
                D(0.01),
                ctypes.byref(c_tp),
                ctypes.byref(c_new),
            )
            assert c_inflow == inflow
            assert [getattr(c_new, n) for n in TANK_STATE] == [getattr(new, n) for n in TANK_STATE]
    # e_qh <= 0 at the turbine node; the level limits
    args = (60.0, p.impedance, 1.0, -0.5, p.H_r, p.Q_r)
    runner = SurfaceCluster.paper()
    code = k.hc_moc_turbine_boundary(
        ctypes.byref(HcSurfaceCluster.of(runner)), *map(D, args), 0, out, ctypes.byref(err)
    )
    assert code == 1
    with pytest.raises(ModelRangeError) as info:
        moc.turbine_boundary(runner, *args, "deviation")
    assert err.message.decode() == str(info.value)
    tp = p.tank()
    c_tp = HcTankParameters(*(getattr(tp, n) for n in TANK_PARAMETERS))
    for level in (72.5, 49.0, math.nan):
        with pytest.raises(surge_tank.SurgeTankLevelError) as info:
            surge_tank.check_tank_level(level, 12.345678, tp)
        assert k.hc_tank_check_level(D(level), D(12.345678), ctypes.byref(c_tp), ctypes.byref(err))
        assert err.message.decode() == str(info.value)
    assert k.hc_tank_check_level(D(60.0), D(1.0), ctypes.byref(c_tp), ctypes.byref(err)) == 0


def assert_same(m: HcElastic, ref: ElasticPenstockTurbineModel) -> None:
    """Every state of the C model is the Python model's, bit for bit."""
    n = ref.params.N_p
    assert list(m.H[: n + 1]) == ref.H.tolist() and list(m.Q[: n + 1]) == ref.Q.tolist()
    assert (m.c_plus, m.level_index, m.time) == (ref.c_plus, ref.level_index, ref.time)
    assert (m.region.offset, m.region.region_opening, m.region.region_speed) == (
        ref.offset,
        ref.region_opening,
        ref.region_speed,
    )
    if ref.tank is not None:
        assert [getattr(m.tank, n) for n in TANK_STATE] == [
            getattr(ref.tank, n) for n in TANK_STATE
        ]


@pytest.mark.parametrize(
    ("waterway", "runner"), [(w, "paper") for w in TANKS] + [("throttled", "other")]
)
@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
def test_model_walk_is_bit_identical(k, waterway, formulation, runner):
    """Random inputs through all three opening regions, communication steps that are and are
    not multiples of the MOC step (outputs interpolated in between), inputs changed between
    output reads: the nodes, tank, offset and outputs agree exactly, for the paper's runner
    and another one."""
    tank, ks = TANKS[waterway]
    values = {**FIT5, "k_s": ks}
    if runner == "other":
        values.update(OTHER_RUNNER.as_dict())
    code, _, m = c_init(k, values, tank, 0.0, formulation, start=0.5)
    _, ref = python_init(values, tank, 0.0, formulation, start=0.5)
    assert code == 0
    assert_same(m, ref)
    assert k.hc_elastic_tank_level(ctypes.byref(m)) == ref.tank_level
    rated = 1.0 if formulation == "per-unit" else 0.0
    rng = np.random.default_rng(17)
    speed, opening, t = rated, rated, 0.5
    bounds = (0.05, 1.2) if formulation == "per-unit" else (-0.4, 1.0)  # e_qh > 0, all regions
    out, err = (D * 3)(), HcError()
    switched = 0
    for _ in range(300):
        before = ref.offset
        for _ in range(2):  # two reads with other inputs: the region follows each
            opening = float(np.clip(opening + rng.normal(0, 0.08), *bounds))
            speed = float(speed + rng.normal(0, 0.01))
            expected = ref.outputs(speed, opening)
            assert (
                k.hc_elastic_outputs(ctypes.byref(m), D(speed), D(opening), out, ctypes.byref(err))
                == 0
            )
            assert tuple(out) == expected
        switched += ref.offset != before
        h = float(rng.choice([0.01, 0.004, 0.0125, 0.03]))
        ref.time = m.time = t
        ref.step(speed, opening, h)
        assert (
            k.hc_elastic_step(ctypes.byref(m), D(speed), D(opening), D(h), ctypes.byref(err)) == 0
        )
        t = t + h
        assert_same(m, ref)
        assert k.hc_elastic_tank_level(ctypes.byref(m)) == ref.tank_level
    assert switched > 10 and m.level_index > 300  # it crossed the limits, and waves ran
    assert np.ptp(ref.H) > 1.0  # the head along the pipe moved by metres


@pytest.mark.parametrize(
    ("limits", "law", "words"),
    [
        ({"A_s": 20.0, "z_max": 63.0}, lambda t: max(0.0, 1.0 - t / 2.0), "overflows"),
        ({"A_s": 20.0, "z_min": 60.5}, lambda t: min(1.5, 1.0 + t / 2.0), "drains"),
    ],
)
def test_level_limit_stops_where_python_does(k, limits, law, words):
    """Closing (opening) the turbine with a small tank: the step whose MOC level leaves the
    tank fails with SurgeTankLevelError's message; the levels before it stay done, the time
    stays that of the step's start, as in Python."""
    values = {**FIT5, **limits}
    _, ref = python_init(values, True, 0.0, "per-unit")
    code, _, m = c_init(k, values, True, 0.0, "per-unit")
    assert code == 0
    err = HcError()
    t = 0.0
    for _ in range(1000):
        ref.time = m.time = t
        c_code = k.hc_elastic_step(ctypes.byref(m), D(1.0), D(law(t)), D(0.03), ctypes.byref(err))
        try:
            ref.step(1.0, law(t), 0.03)
        except surge_tank.SurgeTankLevelError as exc:
            assert c_code == 1 and err.message.decode() == str(exc)
            assert words in str(exc)
            assert_same(m, ref)
            break
        assert c_code == 0
        t = t + 0.03
    else:
        pytest.fail("the level never left the tank")
    assert m.time == t  # the failed step's start


# -- the FMU in the C host against the pythonfmu FMU ------------------------------------------

OUTPUTS = ["torque", "flow", "head", "tank_level"]


@pytest.fixture(scope="module")
def kinds(native_fmus, native_fmus3, built_fmus, built_fmus3):
    return {2: (native_fmus, built_fmus), 3: (native_fmus3, built_fmus3)}


def compare(native_host, kinds, fmi, protocol, tmp_path):
    """Native in the host, pythonfmu in fmpy: the same grid, every output to 1e-12 relative
    (to the column's magnitude, at least 1 for the per-unit quantities)."""
    native, python = kinds[fmi]
    run = run_host(native_host, native["ElasticPenstockTurbine"], protocol, tmp_path)
    assert run.returncode == 0 and run.fails == [], (run.fails, run.logs)
    ref = run_fmpy(python["ElasticPenstockTurbine"], protocol)
    assert ref.failure is None
    assert run.rows.shape == ref.rows.shape == (round(protocol.stop / protocol.step) + 1, 5)
    assert np.array_equal(run.rows[:, 0], ref.rows[:, 0])
    scale = np.maximum(np.abs(ref.rows[:, 1:]).max(axis=0), 1.0)
    err = np.abs(run.rows[:, 1:] - ref.rows[:, 1:]).max(axis=0) / scale
    assert np.all(err <= 1e-12), dict(zip(OUTPUTS, err, strict=True))
    return run.rows


@pytest.mark.parametrize("fmi", [2, 3])
def test_opening_step_matches_pythonfmu(native_host, kinds, fmi, tmp_path):
    """Deviation, from a reservoir: the opening steps down, up through both region limits and
    back, and the speed steps; the water hammer of each step runs through the pipe."""
    p = Protocol(
        2.0,
        0.01,
        reals={n: FIT5[n] for n in ("T_w", "L_p", "N_p")},
        inputs=[
            ("opening", 0.3, -0.3),
            ("speed", 0.5, 0.05),
            ("opening", 0.8, 0.7),
            ("opening", 1.2, 0.9),
            ("opening", 1.6, 0.2),
        ],
        outputs=OUTPUTS,
    )
    rows = compare(native_host, kinds, fmi, p, tmp_path)
    assert np.ptp(rows[:, 3]) > 0.1  # the head moved (water hammer)


@pytest.mark.parametrize("fmi", [2, 3])
def test_closure_with_a_throttled_tank_matches_pythonfmu(native_host, kinds, fmi, tmp_path):
    """Per-unit, a throttled surge tank upstream, the opening closed from 1 to 0.1 in 1.8 s in
    steps of 0.05 s, a communication step of 4 ms against the MOC's 10 ms: the outputs
    interpolated between MOC levels agree too."""
    closure = [("opening", 0.1 + 0.05 * i, 1.0 - 0.025 * (i + 1)) for i in range(36)]
    p = Protocol(
        2.5,
        0.004,
        reals={"T_w": 2.0, "L_p": 300.0, "N_p": 25.0, "k_s": 1.7e-3},
        booleans={"surge_tank": True},
        integers={"formulation": FORMULATION.value("per-unit")},
        inputs=[("speed", 0.0, 1.0), ("opening", 0.0, 1.0), ("speed", 1.0, 1.02), *closure],
        outputs=OUTPUTS,
    )
    rows = compare(native_host, kinds, fmi, p, tmp_path)
    assert rows[:, 3].max() > 1.1 and np.ptp(rows[:, 4]) > 1e-3  # head rise, tank level moved


@pytest.mark.parametrize("fmi", [2, 3])
def test_surge_tank_overflow_is_a_discard_with_the_message(native_host, kinds, fmi, tmp_path):
    """A small tank overflows during a closure: the native FMU returns Discard at the step
    where the pythonfmu FMU returns False, with the level and time in the log, the rows up to
    there the same; the host carries on to free the instance."""
    native, python = kinds[fmi]
    closure = [("opening", 0.05 * i, 1.0 - 0.025 * i) for i in range(41)]
    p = Protocol(
        6.0,
        0.01,
        reals={"T_w": 2.0, "L_p": 300.0, "N_p": 25.0, "A_s": 20.0, "z_max": 63.0},
        booleans={"surge_tank": True},
        integers={"formulation": FORMULATION.value("per-unit")},
        inputs=[("speed", 0.0, 1.0), *closure],
        outputs=OUTPUTS,
    )
    run = run_host(native_host, native["ElasticPenstockTurbine"], p, tmp_path)
    ref = run_fmpy(python["ElasticPenstockTurbine"], p)
    assert ref.failure is not None and ref.failure[1] == 2  # pythonfmu: Discard
    assert run.returncode == 2 and run.fails == [f"fmi{fmi}DoStep 2"]
    assert run.rows.shape == ref.rows.shape and np.array_equal(run.rows, ref.rows)
    t_end = ref.failure[0] + p.step
    [log] = run.logs
    # logged as what it is: a Discard, category logStatusDiscard (hosts count Error as failure)
    assert log.startswith("2 logStatusDiscard: ElasticPenstockTurbine: surge tank overflows at ")
    assert log.endswith(f"above the overflow level z_max = 63 m in the step to t = {t_end:.6g} s")
    level = float(log.split("level z = ")[1].split(" m")[0])
    assert 63.0 < level < 63.1 and run.rows[:, 4].max() <= 63.0  # never a level past it


def test_courant_check_and_bad_parameters_are_errors_with_the_reason(
    native_host, native_fmus, tmp_path
):
    path = native_fmus["ElasticPenstockTurbine"]
    cases = [
        ({"moc_step": 0.011}, "Courant number a_p*moc_step*N_p/L_p = 1.1 must be 1"),
        ({"N_p": 2.5}, None),  # a count: refused when set, as a whole number of its range
        ({"f_p": -0.5}, None),  # refused by its catalogue range when set
    ]
    for reals, message in cases:
        run = run_host(native_host, path, Protocol(0.1, 0.01, reals=reals), tmp_path)
        assert run.returncode == 3
        if message is None:
            expected = "not a whole number in its range" if "N_p" in reals else "outside its range"
            assert run.fails == ["fmi2SetReal 3"] and expected in run.logs[0], run.logs
            continue
        assert run.fails == ["fmi2EnterInitializationMode 3"]
        assert any(
            log.startswith("3 logStatusError: ElasticPenstockTurbine: ") and message in log
            for log in run.logs
        ), run.logs


def test_fmu_state_is_a_plain_copy_that_restores_the_run(native_fmus):
    """fmi2GetFMUstate at 0.3 s, on to 0.6 s, fmi2SetFMUstate, and again from 0.3 s: the same
    waves, bit for bit; a serialised state outlives its instance."""
    from fmpy import extract as fmpy_extract
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = native_fmus["ElasticPenstockTurbine"]
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy_extract(str(path))
    outputs = [vr[n] for n in OUTPUTS]

    def instance():
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.modelName)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setBoolean([vr["surge_tank"]], [True])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([vr["opening"]], [-0.2])
        return fmu

    def run(fmu, start, n):
        rows = []
        for i in range(n):
            fmu.doStep(start + i * 0.01, 0.01)
            rows.append(fmu.getReal(outputs))
        return rows

    a = instance()
    run(a, 0.0, 30)
    state = a.getFMUstate()
    first = run(a, 0.3, 30)
    a.setFMUstate(state)
    assert run(a, 0.3, 30) == first
    a.setFMUstate(state)
    blob = a.serializeFMUstate(state)
    a.freeFMUstate(state)
    a.terminate()
    a.freeInstance()
    b = instance()
    b.setFMUstate(b.deSerializeFMUstate(blob))
    assert run(b, 0.3, 30) == first
    assert len(blob) > 4 * 8 * (MOC_MAX_REACHES + 1)  # the node arrays, whole
    assert max(r[2] for r in first) - min(r[2] for r in first) > 0.01  # waves
    b.terminate()
    b.freeInstance()
