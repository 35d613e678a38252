"""Failing FMUs and numerical blow-ups: an FMU that returns Discard, Error or Fatal,
raises inside Python, or produces NaN/Inf stops the run with a message naming the FMU, the
variable and the time; the results up to the last good step are written and marked incomplete.
The shaft model's singularities (seal eccentricity >= 1, oil film) are reported the same way."""

from __future__ import annotations

import gc
import json
import math
import re
import sys
import types
import zipfile

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from orchestrator_mocks import MOCK_PATHS, mock_factory, shafting
from reliability_support import CLOSURE, LOAD_STEP, write

from hydrocosim import results
from hydrocosim.cosim.simulators import FMUSimulator
from hydrocosim.errors import FMUError, RunError
from hydrocosim.unit.runner import run_scenario


def _assert_stopped_and_kept(out, block: str, time: float, variable: str | None = None):
    """The run stopped at ``time`` in ``block``; what was computed up to the last good
    communication point is in the result, on disk, and marked incomplete."""
    err = out.result.error
    assert not out.result.complete and isinstance(err, FMUError)
    assert err.block == block and err.time == pytest.approx(time, abs=1e-12)
    assert err.variable == variable
    where = f"{block}.{variable}" if variable else block
    assert str(err).startswith(f"FMU {where} at t = {time:.6g} s: "), str(err)
    assert len(str(err).splitlines()) == 1
    frame = out.result.frame
    assert len(frame) >= 1 and np.isfinite(frame.to_numpy()).all()
    np.testing.assert_allclose(frame["time"], np.arange(len(frame)) * 0.01, atol=1e-12)
    if out.out_dir is not None:
        summary = json.loads(out.files["summary"].read_text())
        assert summary["complete"] is False and summary["error"] == str(err)
        for kind in ("parquet", "csv"):
            data, meta = getattr(results, f"read_{kind}")(out.files[kind])
            assert meta["complete"] is False and meta["error"] == str(err)
            assert meta["steps_done"] == len(frame) - 1 < meta["n_steps"]
            assert data.to_numpy().tobytes() == frame.to_numpy().tobytes()
    return err, frame


def _fmu_physics(slave) -> types.SimpleNamespace:
    """The block models and errors of the package copy that a loaded FMU's slave runs (the
    package of the shell core its class is built on)."""
    shells = next(
        v.__module__
        for v in vars(slave).values()
        if isinstance(v, type) and v.__module__.endswith(".shells")
    )
    package = shells.rsplit(".", 1)[0]
    blocks = sys.modules[package + ".physics.blocks"]
    errors = sys.modules[package + ".physics.errors"]
    return types.SimpleNamespace(
        PenstockTurbineModel=blocks.PenstockTurbineModel,
        ShaftingBlock=blocks.ShaftingBlock,
        GovernorServoModel=blocks.GovernorServoModel,
        ModelRangeError=errors.ModelRangeError,
    )


def _patched_fmu_factory(block: str, patch):
    """Real FMUs; once ``block`` is instantiated, ``patch(slave_module)`` changes its code. An
    FMU runs its own copy of the package (hydrocosim.fmus.build), imported by its slave module: the
    patch must act on that copy, found through the module the FMU names."""

    def factory(name, path):
        sim = FMUSimulator(name, path)
        if name == block:
            setup = sim.setup

            def patched_setup(*args):
                setup(*args)
                with zipfile.ZipFile(path) as z:
                    module = z.read("resources/slavemodule.txt").decode().strip()
                patch(_fmu_physics(sys.modules[module]))

            sim.setup = patched_setup
        return sim

    return factory


# -- Discard, Error, Fatal from doStep ------------------------------------------------------
def test_discard_names_the_fmu_with_its_own_log_message(built_fmus, tmp_path, monkeypatch):
    # the turbine's head equation becomes singular in the step from 0.03 s (as at a far too
    # large opening change): the PenstockTurbine FMU logs why and discards the step
    def patch(slave):
        calls = {"n": 0}
        model, error = slave.PenstockTurbineModel, slave.ModelRangeError
        step = model.step

        def singular(self, *args):
            calls["n"] += 1
            if calls["n"] == 4:
                raise error("flow-head coefficient e_qh = -0.01 <= 0 (test)")
            return step(self, *args)

        monkeypatch.setattr(model, "step", singular)

    out = run_scenario(
        write(tmp_path, LOAD_STEP),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=built_fmus,
        factory=_patched_fmu_factory("PenstockTurbine", patch),
    )
    err, frame = _assert_stopped_and_kept(out, "PenstockTurbine", 0.03)
    assert err.status == "discard"
    assert str(err) == (
        "FMU PenstockTurbine at t = 0.03 s: fmi2DoStep returned discard (FMU "
        "log: [DISCARD] logStatusDiscard: PenstockTurbine: flow-head coefficient "
        "e_qh = -0.01 <= 0 (test) in the step to t = 0.04 s)"
    )
    assert frame["time"].iloc[-1] == pytest.approx(0.03)
    # each FMU's messages reach its own simulator (fmpy's logger proxy has one callback)
    assert out.result.messages["PenstockTurbine"] == [str(err).split("(FMU log: ")[1][:-1]]
    assert "Shafting" not in out.result.messages


class FaultyFMUSimulator(FMUSimulator):
    """A real FMU whose fmpy call ``function`` fails with ``status`` from ``fail_at`` on, after
    the FMU logged ``message``, as a failing FMU from another tool would."""

    def __init__(
        self,
        name,
        path,
        fail_at: float,
        function: str,
        status: int,
        message: bytes = b"servo position sensor lost",
    ):
        super().__init__(name, path)
        self.fail_at, self.function, self.status, self.message = (
            fail_at,
            function,
            status,
            message,
        )
        self.armed = False

    def setup(self, start_time, stop_time, parameters):
        super().setup(start_time, stop_time, parameters)
        fast = getattr(self, "_fast", None)  # direct C functions (getReal, setReal, doStep)
        if fast is not None:
            i = {"fmi2GetReal": 0, "fmi2DoStep": 2}[self.function]
            real_c = fast[i]

            def failing_c(*args):
                if self.armed:
                    self._log(self.status, b"logStatusError", self.message)
                    return self.status
                return real_c(*args)

            self._fast = (*fast[:i], failing_c, *fast[i + 1 :])
        fmu = self._fmu
        name = {"fmi2DoStep": "doStep", "fmi2GetReal": "fmi2GetReal"}[self.function]
        real = getattr(fmu, name)

        def failing(*args):
            if self.armed:
                self._log(self.status, b"logStatusError", self.message)
                raise FMICallException(self.function, self.status)
            return real(*args)

        setattr(fmu, name, failing)

    def do_step(self, time, step):
        self.armed = self.function == "fmi2DoStep" and time >= self.fail_at - 1e-9
        super().do_step(time, step)
        self.armed = self.function == "fmi2GetReal" and time + step >= self.fail_at - 1e-9


@pytest.mark.parametrize(
    ("function", "status", "label"),
    [("fmi2DoStep", 3, "error"), ("fmi2DoStep", 4, "fatal"), ("fmi2GetReal", 3, "error")],
)
def test_error_and_fatal_stop_the_run_with_the_fmu_log_and_keep_the_results(
    built_fmus, tmp_path, function, status, label
):
    made = {}

    def factory(name, path):
        if name == "GovernorServo":
            made[name] = FaultyFMUSimulator(name, path, 0.05, function, status)
        else:
            made[name] = FMUSimulator(name, path)
        return made[name]

    out = run_scenario(
        write(tmp_path, CLOSURE),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=built_fmus,
        factory=factory,
    )
    # doStep from 0.05 fails: 0.05 is the last good point; getReal at 0.05 fails: 0.04 is
    err, frame = _assert_stopped_and_kept(out, "GovernorServo", 0.05)
    assert err.status == label
    assert f"{function} returned {label}" in str(err)
    assert "(FMU log: [" + label.upper() + "] logStatusError: servo position sensor lost)" in (
        str(err)
    )
    assert frame["time"].iloc[-1] == pytest.approx(0.05 if function == "fmi2DoStep" else 0.04)
    gov = made["GovernorServo"]
    assert gov._fmu is None and gov._worst == status  # closed as the FMI state machine allows
    gc.collect()  # the interpreter survives the failed instance


def test_python_exception_inside_an_fmu_is_fatal_with_the_exception_named(
    built_fmus, tmp_path, monkeypatch
):
    def patch(slave):
        calls = {"n": 0}
        step = slave.ShaftingBlock.step

        def seizing(self, *args):
            calls["n"] += 1
            if calls["n"] == 4:
                raise RuntimeError("guide bearing seized")
            return step(self, *args)

        monkeypatch.setattr(slave.ShaftingBlock, "step", seizing)

    out = run_scenario(
        write(tmp_path, CLOSURE),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=built_fmus,
        factory=_patched_fmu_factory("Shafting", patch),
    )
    err, frame = _assert_stopped_and_kept(out, "Shafting", 0.03)
    assert err.status == "fatal" and "fmi2DoStep returned fatal" in str(err)
    assert "RuntimeError('guide bearing seized')" in str(err)
    assert frame["time"].iloc[-1] == pytest.approx(0.03)


# -- NaN and Inf ----------------------------------------------------------------------------
def test_nan_output_of_an_fmu_names_the_variable_and_the_time(built_fmus, tmp_path, monkeypatch):
    def patch(slave):
        steps = {"n": 0}
        model = slave.PenstockTurbineModel
        step, outputs = model.step, model.outputs

        def counting_step(self, *args):
            steps["n"] += 1
            return step(self, *args)

        def nan_torque(self, *args):
            m, q, h = outputs(self, *args)
            return (math.nan if steps["n"] >= 3 else m), q, h

        monkeypatch.setattr(model, "step", counting_step)
        monkeypatch.setattr(model, "outputs", nan_torque)

    out = run_scenario(
        write(tmp_path, CLOSURE),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=built_fmus,
        factory=_patched_fmu_factory("PenstockTurbine", patch),
    )
    err, frame = _assert_stopped_and_kept(out, "PenstockTurbine", 0.03, "torque")
    assert str(err) == "FMU PenstockTurbine.torque at t = 0.03 s: output is nan"
    assert frame["time"].iloc[-1] == pytest.approx(0.02)  # the last good point


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_inf_or_nan_from_a_mock_block_stops_the_run(tmp_path, bad):
    def factory(name, path):
        if name != "Shafting":
            return mock_factory()(name, path)
        sim = shafting()
        good = sim.outputs_fn
        sim.outputs_fn = lambda t, s, u, p: {
            **good(t, s, u, p),
            **({"x2": bad} if t >= 0.07 - 1e-9 else {}),
        }
        return sim

    out = run_scenario(
        write(tmp_path, CLOSURE),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=MOCK_PATHS,
        factory=factory,
    )
    err, frame = _assert_stopped_and_kept(out, "Shafting", 0.07, "x2")
    assert str(err) == f"FMU Shafting.x2 at t = 0.07 s: output is {bad}"
    assert len(frame) == 7


def test_an_unexpected_exception_keeps_the_results_too(tmp_path):
    def factory(name, path):
        sim = mock_factory()(name, path)
        if name == "GovernorServo":
            step = sim.step_fn

            def broken(t, dt, s, u, p):
                if t >= 0.05 - 1e-9:
                    raise ZeroDivisionError("adapter bug")
                return step(t, dt, s, u, p)

            sim.step_fn = broken
        return sim

    out = run_scenario(
        write(tmp_path, CLOSURE),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=MOCK_PATHS,
        factory=factory,
    )
    err = out.result.error
    assert isinstance(err, RunError) and not out.result.complete
    assert str(err) == (
        "run stopped at t = 0.05 s by an unexpected error: ZeroDivisionError: adapter bug"
    )
    assert isinstance(err.__cause__, ZeroDivisionError)
    assert out.result.frame["time"].iloc[-1] == pytest.approx(0.05)
    assert json.loads(out.files["summary"].read_text())["complete"] is False


# -- the shaft model's singularities -----------------------------------------------------
def test_seal_singularity_stops_the_run_at_the_step_that_reaches_it(built_fmus, tmp_path):
    # started centred at rest, the rotor's whirl overshoots its 0.2 mm orbit: with a 0.3 mm
    # seal clearance the seal eccentricity reaches 1 within the first revolution
    path = write(
        tmp_path, LOAD_STEP + "\n[parameters]\nstart_on_rated_orbit = false\nc_s = 3.0e-4\n"
    )
    out = run_scenario(path, out_dir=tmp_path / "out", plots=False, fmu_paths=built_fmus)
    t = out.result.error.time
    err, frame = _assert_stopped_and_kept(out, "Shafting", t)
    assert err.status == "discard" and 0.0 < t < 0.5
    log = re.search(
        r"\(FMU log: \[DISCARD\] logStatusDiscard: Shafting: seal eccentricity "
        r"e = r1/c_s = ([0-9.]+) reaches 1 \(r1 = ([0-9.e-]+) m, c_s = 0\.0003 m\) "
        r"in the step to t = ([0-9.]+) s\)$",
        str(err),
    )
    assert log is not None, str(err)
    assert float(log.group(1)) >= 1.0 and float(log.group(3)) == pytest.approx(t + 0.01)
    assert frame["time"].iloc[-1] == pytest.approx(t)
    assert frame["Shafting.r1"].max() < 3.0e-4  # every kept point is inside the seal


def test_oil_film_singularity_of_a_numerical_blow_up(slave):
    """RK4 with a 0.25 s substep is unstable for the lateral modes: the orbit grows without
    bound; with the seal and the air gap moved out of the way (10 km: outside the catalogue's
    physical ranges, which the master refuses, so set on the shell itself) it reaches the oil
    film's limit x1^2 + y1^2 = 1 (Eq. 14-15), which the step detects and discards."""
    slave.c_s = slave.delta0 = 1.0e4
    slave.substep, slave.formulation, slave.T_ab = 0.25, 2, 8.0  # per-unit
    slave.enter_initialization_mode()
    slave.torque, slave.load_torque, slave.flow, slave.head = 1.0, 0.0, 1.0, 1.0
    slave.exit_initialization_mode()
    t = 0.0
    while slave.do_step(t, 0.25):
        assert t < 5.0, "no blow-up"
        t += 0.25
    message = [m.msg for m in slave.log_queue][-1]
    assert message.startswith("Shafting: oil film singular: x1^2 + y1^2 = ")
    assert message.endswith(f"reaches 1 (Eq. 14-15) in the step to t = {t + 0.25:.6g} s")
    assert math.hypot(slave.x1, slave.y1) < 1.0  # the step was undone


def test_seal_clearance_below_the_orbit_fails_initialisation_naming_c_s(built_fmus, tmp_path):
    path = write(tmp_path, CLOSURE + "\n[parameters]\nc_s = 2.0e-4\n")
    out = run_scenario(path, out_dir=tmp_path / "out", plots=False, fmu_paths=built_fmus)
    err = out.result.error
    assert isinstance(err, FMUError) and err.block == "Shafting" and err.time == 0.0
    assert err.status == "fatal" and len(str(err).splitlines()) == 1
    assert "fmi2EnterInitializationMode returned fatal" in str(err)
    assert re.search(
        r"Shafting: cannot start on the rated orbit: the seal clearance parameter "
        r"c_s = 0\.0002 m is too small for the rated orbit of radius "
        r"r1 = 0\.000201\d* m",
        str(err),
    ), str(err)
    assert len(out.result.frame) == 0
    summary = json.loads(out.files["summary"].read_text())
    assert summary["complete"] is False and summary["error"] == str(err)
    gc.collect()


# -- the Shafting slave itself (no FMU): outputs never raise; the end of a step is checked --
@pytest.fixture
def slave():
    import hydrocosim.fmus.slaves.hydrocosim_shafting as module

    return module.Shafting(instance_name="test")


def test_shafting_outputs_are_nan_outside_the_range_never_an_exception(slave):
    c_s = slave._block.model.params.c_s
    slave._block.state = [0.0, 0.0, 1.5 * c_s, 0.0, 0.0, 0.0]  # past the seal clearance
    assert math.isnan(slave.angular_acceleration) and math.isnan(slave.reaction_torque)
    assert slave.x1 == 1.5 * c_s and slave.speed == 0.0 and math.isfinite(slave.omega)
    messages = [m.msg for m in slave.log_queue]
    assert any(
        "output angular_acceleration is undefined" in m and "seal eccentricity" in m
        for m in messages
    ), messages
    slave._block.state = [0.0, math.inf, 0.0, 0.0, 0.0, 0.0]
    assert math.isnan(slave.x2) and math.isnan(slave.y2)  # cos(inf) raises ValueError


def test_shafting_step_ending_past_a_singularity_is_discarded_and_undone(slave, monkeypatch):
    before = list(slave._block.state)
    c_s = slave._block.model.params.c_s

    def overshoot(*args):  # RK4 stages inside the range, the end of the step past it
        slave._block.state = [0.0, 0.1, 1.01 * c_s, 0.0, 0.0, 0.0]

    monkeypatch.setattr(slave._block, "step", overshoot)
    assert slave.do_step(0.5, 0.01) is False
    assert slave._block.state == before and slave._steps == 0
    (message,) = [m.msg for m in slave.log_queue]
    assert message.startswith("Shafting: seal eccentricity e = r1/c_s = 1.01 reaches 1")
    assert message.endswith("in the step to t = 0.51 s")
    monkeypatch.undo()
    assert slave.do_step(0.0, 0.01) is True and slave._steps == 1


def test_shafting_start_failure_names_the_air_gap_when_the_seal_is_not_the_cause(slave):
    from hydrocosim.fmus.physics.shaft_forces import ShaftModelRangeError

    slave.delta0 = 1.0e-4  # an air gap smaller than the 0.2 mm orbit
    with pytest.raises(ShaftModelRangeError) as exc:
        slave.enter_initialization_mode()
    text = str(exc.value)
    assert text.startswith("Shafting: cannot start on the rated orbit: rotor eccentricity r1 = ")
    assert "reaches the air gap delta0 = 0.0001 m" in text and "check the parameters delta0" in (
        text
    )
    assert [m.msg for m in slave.log_queue] == [text]  # logged too (pythonfmu may drop either)
