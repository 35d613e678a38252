"""The native FMUs in a host without Python: tests/native_host/host.c, compiled here with the
system C compiler and started with an empty environment, loads each FMU's binary (FMI 2.0 and
3.0), steps it and prints its outputs. Each run is held to the pythonfmu FMU of the block run by
fmpy with the same protocol (to 1e-12), and every failure is a status and a logged message with
the host alive. With wine, the win64 binary runs in the same host built with mingw-w64."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from native_support import (
    Protocol,
    compile_host,
    extract,
    host_arguments,
    parse_host_output,
    run_fmpy,
    run_host,
    wine,
)

from hydrocosim.fmus.native import build as native_build
from hydrocosim.fmus.physics.blocks import ShaftingBlock
from hydrocosim.fmus.physics.errors import ModelRangeError
from hydrocosim.fmus.physics.parameters import parameter_values
from hydrocosim.fmus.tables import LAW_POINTS


@pytest.fixture(scope="module")
def kinds(native_fmus, native_fmus3, built_fmus, built_fmus3):
    """(native, pythonfmu) FMUs by FMI version."""
    return {2: (native_fmus, built_fmus), 3: (native_fmus3, built_fmus3)}


def compare(native_host, kinds, fmi, block, protocol, tmp_path, atol=1e-12):
    """Run the native FMU in the host and the pythonfmu FMU in fmpy; the rows must agree."""
    native, python = kinds[fmi]
    run = run_host(native_host, native[block], protocol, tmp_path)
    assert run.returncode == 0 and run.fails == [], (run.fails, run.logs)
    ref = run_fmpy(python[block], protocol)
    assert ref.failure is None
    assert (
        run.rows.shape
        == ref.rows.shape
        == (round(protocol.stop / protocol.step) + 1, 1 + len(protocol.outputs))
    )
    assert np.array_equal(run.rows[:, 0], ref.rows[:, 0])  # the same grid
    err = np.abs(run.rows[:, 1:] - ref.rows[:, 1:]).max(axis=0)
    assert np.all(err <= atol), dict(zip(protocol.outputs, err, strict=True))
    return run.rows


SHAFT_OUT = ["x1", "y1", "x2", "y2", "speed", "angular_acceleration", "omega", "reaction_torque"]


@pytest.mark.parametrize("fmi", [2, 3])
def test_shafting_on_its_rated_orbit_matches_pythonfmu(native_host, kinds, fmi, tmp_path):
    """1 s on the rated orbit (rated inputs): every displacement to 1e-12 m."""
    p = Protocol(1.0, 0.01, outputs=SHAFT_OUT)
    rows = compare(native_host, kinds, fmi, "Shafting", p, tmp_path)
    assert np.abs(rows[:, 1]).max() == pytest.approx(0.205e-3, rel=0.01)  # the 0.205 mm orbit


@pytest.mark.parametrize("fmi", [2, 3])
def test_shafting_with_a_torque_step_and_per_unit_inputs(native_host, kinds, fmi, tmp_path):
    p = Protocol(
        1.0,
        0.01,
        reals={"T_ab": 8.0, "substep": 0.0025},
        integers={"formulation": 2},  # per-unit
        inputs=[
            ("torque", 0.0, 1.0),
            ("flow", 0.0, 1.0),
            ("head", 0.0, 1.0),
            ("torque", 0.3, 1.2),
            ("head", 0.5, 1.1),
        ],
        outputs=SHAFT_OUT,
    )
    rows = compare(native_host, kinds, fmi, "Shafting", p, tmp_path)
    assert rows[-1, 5] > 1.0 + 1e-3  # the speed rises after the torque step


@pytest.mark.parametrize("fmi", [2, 3])
def test_governor_with_constant_speed_matches_pythonfmu(native_host, kinds, fmi, tmp_path):
    p = Protocol(
        2.0,
        0.01,
        inputs=[("speed", 0.0, 0.01), ("angular_acceleration", 0.0, 0.002)],
        outputs=["opening", "opening_rate"],
    )
    rows = compare(native_host, kinds, fmi, "GovernorServo", p, tmp_path)
    assert rows[-1, 1] < -0.05  # the PID closes the vanes


@pytest.mark.parametrize("fmi", [2, 3])
def test_governor_with_a_closure_law_matches_pythonfmu(native_host, kinds, fmi, tmp_path):
    p = Protocol(
        6.0,
        0.05,
        integers={"mode": 2, "formulation": 2, "closure_law_points": 4},  # law, per-unit
        arrays={"closure_law_time": [0, 3, 5, 6], "closure_law_opening": [1, 0.7, 0.8, 0]},
        outputs=["opening", "opening_rate"],
    )
    rows = compare(native_host, kinds, fmi, "GovernorServo", p, tmp_path)
    assert rows[-1, 1] == 0.0 and rows[60, 1] == pytest.approx(0.7)


@pytest.mark.parametrize("fmi", [2, 3])
def test_penstock_turbine_with_an_opening_step_matches_pythonfmu(native_host, kinds, fmi, tmp_path):
    """Per-unit, the opening steps from 1 down through both region limits (0.85, 0.6) and back:
    the torque offset D keeps the torque continuous the same way in C and Python."""
    p = Protocol(
        2.0,
        0.01,
        reals={"T_w": 2.0},
        integers={"formulation": 2},  # per-unit
        inputs=[
            ("speed", 0.0, 1.0),
            ("opening", 0.0, 1.0),
            ("opening", 0.5, 0.5),
            ("speed", 0.7, 1.05),
            ("opening", 1.2, 0.9),
        ],
        outputs=["torque", "flow", "head"],
    )
    rows = compare(native_host, kinds, fmi, "PenstockTurbine", p, tmp_path)
    assert abs(rows[-1, 2] - 1.0) > 1e-2  # the flow moved


# -- failures: a status and a message, the host alive -----------------------------------------


def test_out_of_range_parameters_are_an_error_with_the_reason(native_host, native_fmus, tmp_path):
    """Refused when set where a value alone is wrong (a range, an Enumeration's items, a count
    beyond the arrays), when the model is built where the values together are (times out of
    order); Error and the reason logged either way."""
    law = {"mode": 2, "closure_law_points": 2}  # mode 2: law
    cases = [
        (  # the catalogue's range (parameters.toml min/max)
            "PenstockTurbine",
            Protocol(0.1, 0.01, reals={"T_w": -1.0}),
            "fmi2SetReal",
            "T_w = -1.0 is outside its range",
        ),
        (  # an excluded bound (parameters.toml min_exclusive): a mass is > 0
            "Shafting",
            Protocol(0.1, 0.01, reals={"m1": 0.0}),
            "fmi2SetReal",
            "m1 = 0.0 is outside its range (0.0, ",
        ),
        (  # substep's range ([fmu_parameters] of parameters.toml): (0, 1] s
            "GovernorServo",
            Protocol(0.1, 0.01, reals={"substep": 0.0}),
            "fmi2SetReal",
            "substep = 0.0 is outside its range (0.0, 1.0]",
        ),
        (
            "PenstockTurbine",
            Protocol(0.1, 0.01, reals={"substep": 2.0}),
            "fmi2SetReal",
            "substep = 2.0 is outside its range (0.0, 1.0]",
        ),
        (  # an Enumeration's items: 1 pid, 2 law
            "GovernorServo",
            Protocol(0.1, 0.01, integers={"mode": 3}),
            "fmi2SetInteger",
            "mode = 3 is outside its range [1, 2]",
        ),
        (
            "Shafting",
            Protocol(0.1, 0.01, integers={"formulation": 0}),
            "fmi2SetInteger",
            "formulation = 0 is outside its range [1, 2]",
        ),
        (  # more points than the arrays hold: the count's maximum
            "GovernorServo",
            Protocol(0.1, 0.01, integers={"closure_law_points": LAW_POINTS + 1}),
            "fmi2SetInteger",
            f"closure_law_points = {LAW_POINTS + 1} is outside its range [1, {LAW_POINTS}]",
        ),
        (  # an opening outside [0, 1]
            "GovernorServo",
            Protocol(0.1, 0.01, arrays={"closure_law_opening": [1.0, 1.5]}),
            "fmi2SetReal",
            "closure_law_opening[2] = 1.5 is outside its range [0.0, 1.0]",
        ),
        (  # times out of order: when the law is built, entering initialisation
            "GovernorServo",
            Protocol(0.1, 0.01, integers=law, arrays={"closure_law_time": [0.0, 0.0]}),
            "fmi2EnterInitializationMode",
            "closure law times must increase strictly, got [0.0, 0.0]",
        ),
    ]
    for block, p, call, message in cases:
        run = run_host(native_host, native_fmus[block], p, tmp_path)
        assert run.returncode == 3 and run.fails == [f"{call} 3"], block
        assert any(message in log and log.startswith("3 logStatusError") for log in run.logs), (
            run.logs
        )


def test_seal_clearance_at_start_is_an_error_naming_the_parameter(
    native_host, native_fmus, tmp_path
):
    values = parameter_values("table1", block="Shafting") | {"c_s": 1e-4}
    with pytest.raises(ModelRangeError) as info:
        ShaftingBlock(values, "deviation", True)
    expected = "Shafting: " + ShaftingBlock.start_failure(values, "deviation", info.value)
    run = run_host(
        native_host, native_fmus["Shafting"], Protocol(0.1, 0.01, reals={"c_s": 1e-4}), tmp_path
    )
    assert run.returncode == 3
    assert run.logs == [f"3 logStatusError: {expected}"]


@pytest.mark.parametrize("fmi", [2, 3])
def test_seal_clearance_blow_up_is_a_discard_at_the_same_step(native_host, kinds, fmi, tmp_path):
    """Started at rest with a seal clearance smaller than the orbit: the orbit grows into it;
    the step that reaches it returns Discard with the reason in the log, where the pythonfmu
    FMU returns False, and the host carries on to free the instance."""
    native, python = kinds[fmi]
    p = Protocol(
        2.0,
        0.01,
        reals={"c_s": 1.5e-4},
        booleans={"start_on_rated_orbit": False},
        outputs=["x1", "y1", "r1"],
    )
    run = run_host(native_host, native["Shafting"], p, tmp_path)
    ref = run_fmpy(python["Shafting"], p)
    assert ref.failure is not None and ref.failure[1] == 2  # pythonfmu: Discard
    assert run.returncode == 2 and run.fails == [f"fmi{fmi}DoStep 2"]
    assert len(run.rows) == len(ref.rows)  # the same last good point
    np.testing.assert_allclose(run.rows, ref.rows, rtol=0, atol=1e-12)
    t_end = ref.failure[0] + p.step
    assert run.logs == [
        f"2 logStatusDiscard: Shafting: seal eccentricity e = r1/c_s = {_e(run)} reaches 1 "
        f"(r1 = {_r1(run)} m, c_s = 0.00015 m) in the step to t = {t_end:.6g} s"
    ]


def _e(run) -> str:
    return run.logs[0].split("r1/c_s = ")[1].split(" ")[0]


def _r1(run) -> str:
    return run.logs[0].split("(r1 = ")[1].split(" ")[0]


def test_outputs_outside_the_model_range_are_nan_with_a_warning(native_host, native_fmus, tmp_path):
    """The head equation is singular at e_qh = 0.17 + 0.4 y <= 0 (y <= -0.425)."""
    p = Protocol(0.02, 0.01, inputs=[("opening", 0.01, -0.5)], outputs=["torque", "flow", "head"])
    run = run_host(native_host, native_fmus["PenstockTurbine"], p, tmp_path)
    assert np.isfinite(run.rows[0]).all()
    assert np.isnan(run.rows[1, 1]) and np.isnan(run.rows[1, 3]) and run.rows[1, 2] == 0.0
    assert (
        "1 logStatusWarning: PenstockTurbine: output torque is undefined at the current "
        "state: flow-head coefficient e_qh = 0.17 + 0.4 y = -0.03 <= 0" in run.logs[0]
    )


def test_a_wrong_token_is_refused(native_host, native_fmus, tmp_path):
    path = native_fmus["GovernorServo"]
    args = host_arguments(path, extract(path, tmp_path), Protocol(0.1, 0.01), "linux64")
    args[2] = "{not-the-token}"
    done = subprocess.run([str(native_host), *args], env={}, capture_output=True, text=True)
    run = parse_host_output(done.returncode, done.stdout)
    assert run.returncode == 3 and run.fails == ["fmi2Instantiate 3"]
    assert "instantiation token '{not-the-token}' is not this FMU's" in run.logs[0]


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmu_state_restores_the_run(native_host, kinds, fmi, tmp_path):
    """Saved at 0.3 s and restored at 0.6 s: the run from 0.6 s repeats the one from 0.3 s."""
    native, _ = kinds[fmi]
    p = Protocol(
        1.0, 0.01, inputs=[("torque", 0.0, 0.02)], outputs=SHAFT_OUT, save=0.3, restore=0.6
    )
    run = run_host(native_host, native["Shafting"], p, tmp_path)
    assert run.returncode == 0 and run.restored == 61
    after_save = run.rows[31:61, 1:]
    after_restore = run.rows[61:91, 1:]
    assert np.array_equal(after_save, after_restore)
    assert not np.array_equal(run.rows[1:31, 1:], after_save)


def test_serialized_fmu_state_round_trips_through_fmpy(native_fmus):
    """fmi2SerializeFMUstate / fmi2DeSerializeFMUstate: a state outlives its instance."""
    from fmpy import extract as fmpy_extract
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = native_fmus["GovernorServo"]
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy_extract(str(path))

    def instance():
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="GovernorServo")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setInteger([vr["mode"], vr["closure_law_points"]], [2, 2])  # law, two points
        points = [vr[f"closure_law_{a}[{i}]"] for a in ("time", "opening") for i in (1, 2)]
        fmu.setReal(points, [0.0, 2.0, 1.0, 0.5])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        return fmu

    a = instance()
    for k in range(50):
        a.doStep(k * 0.01, 0.01)
    blob = a.serializeFMUstate(a.getFMUstate())
    opening = a.getReal([vr["opening"]])
    a.terminate()
    a.freeInstance()
    b = instance()
    b.setFMUstate(b.deSerializeFMUstate(blob))
    assert b.getReal([vr["opening"]]) == opening == [pytest.approx(-0.125)]
    b.doStep(0.5, 0.01)
    assert b.getReal([vr["opening"]]) == [pytest.approx(-0.1275)]
    assert b.getInteger([vr["mode"], vr["closure_law_points"]]) == [2, 2]
    assert b.getReal([vr["closure_law_time[2]"], vr["closure_law_opening[2]"]]) == [2.0, 0.5]
    b.terminate()
    b.freeInstance()


def test_parameters_set_in_initialisation_mode_rebuild_the_model(native_fmus):
    """As the pythonfmu shells (and for ecos, which sets parameters after entering
    initialisation mode): outputs read there come from the parameters as they are."""
    from fmpy import extract as fmpy_extract
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = native_fmus["Shafting"]
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid, unzipDirectory=fmpy_extract(str(path)), modelIdentifier="Shafting"
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    assert fmu.getReal([vr["speed"], vr["omega"]]) == [0.0, 20.0]
    fmu.setInteger([vr["formulation"]], [2])  # per-unit
    fmu.setReal([vr["torque"], vr["flow"], vr["head"], vr["T_ab"]], [1.0, 1.0, 1.0, 8.0])
    speed, omega, acc = fmu.getReal([vr["speed"], vr["omega"], vr["angular_acceleration"]])
    assert (speed, omega) == (1.0, 20.0) and acc == pytest.approx(0.125, abs=1e-5)
    fmu.exitInitializationMode()
    with pytest.raises(Exception, match="fmi2SetReal"):  # fixed after initialisation
        fmu.setReal([vr["T_ab"]], [9.0])
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.slow
def test_win64_binary_runs_under_wine(native_fmus, native_fmus3, tmp_path):
    """The same host, cross-compiled with mingw-w64, loads the win64 binary under wine and
    steps it; its orbit is the linux64 one to rounding (another C library's libm)."""
    loader = wine()
    mingw = native_build.windows_compiler()
    if loader is None or mingw is None:
        pytest.skip(
            "needs wine64 (apt-get install wine64) and mingw-w64 (gcc-mingw-w64-x86-64): "
            f"wine {'found' if loader else 'missing'}, mingw {'found' if mingw else 'missing'}"
        )
    host = compile_host(tmp_path, mingw, "host.exe")
    env = {"HOME": str(tmp_path), "WINEPREFIX": str(tmp_path / "wine"), "WINEDEBUG": "-all"}
    for fmus, platform in ((native_fmus, "win64"), (native_fmus3, "x86_64-windows")):
        path = fmus["Shafting"]
        unzipped = extract(path, tmp_path)
        p = Protocol(0.05, 0.01, outputs=["x1", "y1", "speed"])
        args = host_arguments(path, unzipped, p, platform)
        args[1] = "Z:" + args[1].replace("/", "\\")
        done = subprocess.run(
            [loader, str(host), *args], env=env, capture_output=True, text=True, timeout=600
        )
        run = parse_host_output(done.returncode, done.stdout)
        assert run.returncode == 0 and run.fails == [], (done.stdout, done.stderr[-500:])
        linux = run_host(compile_host(tmp_path), path, p, tmp_path)
        assert run.rows.shape == (6, 4)
        np.testing.assert_allclose(run.rows, linux.rows, rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("fmi", [2, 3])
def test_reset_gives_a_fresh_instance(kinds, fmi):
    """fmi2Reset/fmi3Reset: defaults back, the model rebuilt; the same run again, bit for bit."""
    from fmpy import extract as fmpy_extract
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    path = kinds[fmi][0]["Shafting"]
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    cls = FMU2Slave if fmi == 2 else FMU3Slave
    token = md.guid if fmi == 2 else md.instantiationToken
    fmu = cls(guid=token, unzipDirectory=fmpy_extract(str(path)), modelIdentifier="Shafting")
    get = fmu.getReal if fmi == 2 else fmu.getFloat64
    set_ = fmu.setReal if fmi == 2 else fmu.setFloat64
    fmu.instantiate()

    def run(torque: float) -> list[float]:
        if fmi == 2:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
        else:
            fmu.enterInitializationMode(startTime=0.0)
        set_([vr["torque"]], [torque])
        fmu.exitInitializationMode()
        for k in range(20):
            fmu.doStep(k * 0.01, 0.01)
        return get([vr["x1"], vr["speed"], vr["torque"]])

    first = run(0.05)
    with pytest.raises(Exception, match=r"SetReal|SetFloat64"):  # fixed after initialisation
        set_([vr["c_s"]], [0.004])
    fmu.reset()
    assert get([vr["torque"], vr["c_s"]]) == [0.0, 0.003]  # the start values again
    assert run(0.05) == first and first[1] > 1e-4
    fmu.terminate()
    fmu.freeInstance()
