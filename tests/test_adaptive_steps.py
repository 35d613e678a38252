"""Error-controlled communication steps (docs/coupling.md): the controller, the error it
estimates, reproducible results, rejected steps that leave no trace, known events hit exactly,
and what a run records."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from orchestrator_mocks import oscillator

from hydrocosim.cosim import Connection, Execution, make_algorithm
from hydrocosim.cosim.algorithms import CouplingAlgorithm
from hydrocosim.cosim.step_control import StepControl, StepController
from hydrocosim.errors import ModelError, ScenarioError
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1] / "scenarios"
LOAD = ROOT / "load" / "decrease-5.toml"
CLOSURE = ROOT / "closure" / "fit5" / "case-1.1.toml"
OSC = [Connection.parse("B.y", "A.y"), Connection.parse("A.x", "B.x")]
SHORT_LOAD = {
    "fmus.kind": "native",
    "scenario.end_time": 1.5,
    "load.changes": [{"time": 0.3, "value": -0.05}],
    "coupling.step": "adaptive",
}


def oscillator_run(scheme: str, extrapolation: str, control: StepControl, sims=None):
    sims = sims or oscillator()
    ex = Execution(
        sims,
        OSC,
        make_algorithm(scheme, ("A", "B"), extrapolation),
        start=0.0,
        stop=10.0,
        step=control,
    )
    return ex.run()


def oscillator_error(frame) -> float:
    t = frame["time"].to_numpy()
    return float(np.max(np.abs(frame["A.x"].to_numpy() - np.cos(t))))


# -- the controller -------------------------------------------------------------------------
def test_controller_rejects_above_tolerance_and_does_not_grow_after_a_rejection():
    c = StepControl(min_step=1e-4, max_step=1.0)
    ctl = StepController(c, order=2.0)
    accept, h = ctl.judge(4.0, 0.1)  # err 4: reject, shrink by 0.9/sqrt(4)
    assert not accept and h == pytest.approx(0.1 * 0.9 / 2.0)
    accept, h = ctl.judge(1e-6, 0.045)  # tiny error right after a rejection: no growth
    assert accept and h == pytest.approx(0.045)
    accept, h = ctl.judge(1e-6, 0.045)  # later it grows, by at most fac_max
    assert accept and h == pytest.approx(0.045 * c.fac_max)
    accept, h = ctl.judge(1e9, c.min_step)  # at the smallest step: accepted whatever
    assert accept and h == c.min_step
    accept, h = ctl.judge(float("nan"), 0.1)
    assert not accept and h == pytest.approx(0.1 * c.fac_min)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"rtol": -1.0},
        {"rtol": 0.0, "atol": 0.0},
        {"min_step": 0.0},
        {"min_step": 0.2, "max_step": 0.1},
        {"initial_step": 5.0},
    ],
)
def test_step_control_refuses_bad_settings(kwargs):
    with pytest.raises(ValueError):
        StepControl(**kwargs)


# -- accuracy on the two-block oscillator (x = cos t) -------------------------------------
@pytest.mark.parametrize(
    ("scheme", "extrapolation"), [("gauss-seidel", "linear"), ("jacobi", "linear")]
)
def test_error_follows_the_tolerance_with_few_steps(scheme, extrapolation):
    runs = {
        rtol: oscillator_run(scheme, extrapolation, StepControl(rtol=rtol, atol=1e-2 * rtol))
        for rtol in (1e-3, 1e-4)
    }
    e3, e4 = (oscillator_error(runs[r].frame) for r in (1e-3, 1e-4))
    assert 4.0 < e3 / e4 < 25.0  # tolerance proportionality, about 10
    assert e4 < 3e-3
    # second order: ten times the accuracy for about sqrt(10) times the steps
    assert 2.0 < runs[1e-4].steps_done / runs[1e-3].steps_done < 5.0


def test_held_inputs_are_judged_first_order():
    a = oscillator_run("gauss-seidel", "none", StepControl(rtol=1e-2, atol=1e-4))
    b = oscillator_run("gauss-seidel", "linear", StepControl(rtol=1e-2, atol=1e-4))
    assert a.complete and b.complete
    assert a.steps_done > 10 * b.steps_done  # the same tolerance costs far more steps


def test_the_observer_records_the_accepted_points_only():
    result = oscillator_run("gauss-seidel", "linear", StepControl(rtol=1e-3, atol=1e-5))
    times = result.frame["time"].to_numpy()
    assert result.steps_rejected > 0
    assert len(times) == result.steps_done + 1
    assert times[0] == 0.0 and times[-1] == 10.0 and np.all(np.diff(times) > 0)


def test_a_block_that_cannot_restore_its_state_is_refused_before_it_starts():
    sims = oscillator()
    sims["B"].state_support = False
    with pytest.raises(ModelError, match="B declares canGetAndSetFMUstate = false"):
        oscillator_run("gauss-seidel", "linear", StepControl(), sims)
    assert sims["A"].calls == [] and sims["B"].calls == []  # nothing was set up


# -- the unit with native FMUs ---------------------------------------------------------------
def test_adaptive_run_is_reproducible_to_the_bit(native_fmus):
    frames = [
        run_scenario(LOAD, SHORT_LOAD, write=False, plots=False).frame.to_numpy() for _ in range(2)
    ]
    assert frames[0].tobytes() == frames[1].tobytes()


def test_rejected_steps_leave_no_trace(native_fmus, monkeypatch):
    """The accepted step sequence replayed without any rejection gives the same bits: every
    rejected step was undone completely (FMU states, the inputs and outputs at its start, the
    extrapolation's history)."""
    accepted: list[float] = []
    original_accept = CouplingAlgorithm.accept

    def record(self):
        accepted.append(self.step)
        original_accept(self)

    monkeypatch.setattr(CouplingAlgorithm, "accept", record)
    first = run_scenario(LOAD, SHORT_LOAD, write=False, plots=False)
    assert first.complete and first.result.steps_rejected > 0
    monkeypatch.setattr(CouplingAlgorithm, "accept", original_accept)

    calls = iter([*accepted[1:], accepted[-1]])

    def replay(self, error, step):
        return True, next(calls)

    monkeypatch.setattr(StepController, "judge", replay)
    monkeypatch.setattr(StepControl, "first_step", property(lambda self: accepted[0]))
    again = run_scenario(LOAD, SHORT_LOAD, write=False, plots=False)
    assert again.result.steps_rejected == 0 and again.result.steps_done == len(accepted)
    assert again.frame.to_numpy().tobytes() == first.frame.to_numpy().tobytes()


def test_known_events_are_hit_exactly(native_fmus):
    out = run_scenario(
        CLOSURE,
        {"fmus.kind": "native", "coupling.step": "adaptive", "scenario.end_time": 8.0},
        write=False,
        plots=False,
    )
    times = out.frame["time"].to_numpy()
    opening = out.frame["GovernorServo.opening"].to_numpy()
    assert 4.0 in times  # the closure law's kink at (4 s, 0.7)
    # the turbine's region limits 0.85 and 0.6: a communication point on each crossing
    for limit in (0.85, 0.6):
        i = int(np.argmin(np.abs(opening - limit)))
        assert abs(opening[i] - limit) < 1e-4, (limit, opening[i])
    assert out.result.stepping["rejected_crossing"] >= 2


def test_results_json_records_accepted_and_rejected_steps(native_fmus, tmp_path):
    out = run_scenario(LOAD, SHORT_LOAD, out_dir=tmp_path / "out", plots=False)
    meta = json.loads((tmp_path / "out" / "results.json").read_text())
    assert meta["steps_done"] == out.result.steps_done == len(out.frame) - 1
    assert meta["steps_rejected"] == out.result.steps_rejected > 0
    assert meta["n_steps"] is None
    stepping = meta["stepping"]
    assert stepping["steps_rejected"] == stepping["rejected_error"] + stepping["rejected_crossing"]
    assert stepping["rtol"] == StepControl().rtol and stepping["error"] == "inputs"
    assert 0.0 < stepping["smallest_step"] <= stepping["largest_step"] <= stepping["max_step"]
    assert 0.3 in out.frame["time"].to_numpy()  # the load change


def test_an_output_interval_is_a_grid_of_times(native_fmus):
    out = run_scenario(LOAD, {**SHORT_LOAD, "output.interval": 0.25}, write=False, plots=False)
    assert out.frame["time"].tolist() == [0.25 * k for k in range(7)]
    assert out.result.steps_done > 6


# -- the scenario and the command line -----------------------------------------------------
def test_adaptive_fields_in_the_scenario():
    s = load_scenario(LOAD, {"coupling.step": "adaptive", "coupling.rtol": 1e-4})
    control = s.coupling.step_control()
    assert control is not None and control.rtol == 1e-4
    assert load_scenario(LOAD).coupling.step_control() is None
    with pytest.raises(ScenarioError, match=r"coupling.rtol: expected only with step"):
        load_scenario(LOAD, {"coupling.rtol": 1e-4})
    with pytest.raises(
        ScenarioError,
        match=r'coupling.step: expected a valid number \(a step in seconds\) or "adaptive"',
    ):
        load_scenario(LOAD, {"coupling.step": "adaptiv"})
    with pytest.raises(ScenarioError, match=r"coupling.min_step: expected min_step <= max_step"):
        load_scenario(LOAD, {"coupling.step": "adaptive", "coupling.min_step": 1.0})


def test_an_fmu_without_state_support_is_refused_with_one_line(monkeypatch):
    monkeypatch.setattr(
        "hydrocosim.cosim.fmu_simulator.FMUSimulator.can_save_state", property(lambda s: False)
    )
    with pytest.raises(ScenarioError) as info:
        run_scenario(LOAD, {"coupling.step": "adaptive"}, write=False, plots=False)
    message = str(info.value)
    assert "\n" not in message and "coupling.step" in message
    assert "PenstockTurbine (" in message and "canGetAndSetFMUstate = false" in message


def test_step_study_has_adaptive_rows_beside_the_fixed_steps(native_fmus, tmp_path):
    from hydrocosim import api

    study = api.steps(
        CLOSURE,
        [0.01, 0.02],
        schemes=["gauss-seidel+extrapolation"],
        rtols=[1e-6],
        out=tmp_path / "steps",
        fmus="native",
        end_time=3.0,
    )
    fixed = [r for r in study.rows if not r.adaptive]
    adaptive = [r for r in study.rows if r.adaptive]
    assert [r.step for r in fixed] == [0.01, 0.02] and [r.steps for r in fixed] == [300, 150]
    (row,) = adaptive
    assert row.rtol == 1e-6 and np.isnan(row.step) and row.steps > 0 and row.complete
    assert 0.0 < row.mean_step == pytest.approx(3.0 / row.steps)
    assert row.speed_error_max < fixed[1].speed_error_max  # a real error, against the reference
    assert study.orders["gauss-seidel+extrapolation"] is not None  # from the fixed rows
    frame = study.frame
    assert {"steps", "rejected", "rtol", "mean_step"} <= set(frame.columns)
    assert {"steps.csv", "error_vs_step.png", "error_vs_wall.png"} <= set(study.files)


def test_fmi3_fmus_save_and_restore_their_state_too(native_fmus3):
    """FMI 3.0 (fmi3GetFMUState/SetFMUState): rejections happen and the results equal those
    of the FMI 2.0 FMUs of the same kind bit for bit."""
    runs = [
        run_scenario(LOAD, {**SHORT_LOAD, "fmus.fmi": fmi}, write=False, plots=False)
        for fmi in (3, 2)
    ]
    assert all(r.complete for r in runs)
    assert runs[0].result.steps_rejected > 0
    assert runs[0].result.steps_done == runs[1].result.steps_done
    assert runs[0].frame.to_numpy().tobytes() == runs[1].frame.to_numpy().tobytes()
