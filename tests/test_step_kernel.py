"""The master's step loop in C (hydrocosim.cosim.step_kernel) gives the same bits as the
Python loop it executes, for every scheme, fixed and adaptive steps and both kinds of FMU, and
fails as it does."""

from __future__ import annotations

from pathlib import Path

import pytest

from hydrocosim.cosim import algorithms, step_kernel
from hydrocosim.errors import FMUError
from hydrocosim.unit.runner import build_execution, run_scenario
from hydrocosim.unit.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1] / "scenarios"
LOAD = ROOT / "load" / "decrease-5.toml"
CLOSURE = ROOT / "closure" / "fit5" / "case-1.1.toml"
SHORT = {"scenario.end_time": 0.8, "load.changes": [{"time": 0.3, "value": -0.05}]}


def _run(overrides, kernel: bool, monkeypatch):
    """One run, the pythonfmu FMUs loaded once per process (many loaded copies of pythonfmu
    libraries can abort the interpreter at exit: docs/native.md)."""
    from hydrocosim.cosim.fmu_cache import process_fmu_cache

    monkeypatch.setattr(algorithms.CouplingAlgorithm, "use_kernel", kernel)
    factory = process_fmu_cache()
    return run_scenario(LOAD, overrides, write=False, plots=False, factory=factory)


def test_the_kernel_compiles_and_runs_the_unit(native_fmus):
    assert step_kernel.library() is not None  # a C compiler is part of the set-up
    scenario = load_scenario(LOAD, {"fmus.kind": "native", **SHORT})
    execution = build_execution(scenario, LOAD, native_fmus)
    execution.run()
    assert execution.algorithm._kernel is not None


@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
@pytest.mark.parametrize("step", [0.01, "adaptive"])
@pytest.mark.parametrize(
    ("scheme", "extrapolation"),
    [
        ("jacobi", "none"),
        ("jacobi", "linear"),
        ("gauss-seidel", "none"),
        ("gauss-seidel", "linear"),
    ],
)
def test_c_and_python_loops_give_the_same_bits(
    kind, step, scheme, extrapolation, native_fmus, monkeypatch
):
    overrides = {
        **SHORT,
        "fmus.kind": kind,
        "coupling.step": step,
        "coupling.scheme": scheme,
        "coupling.extrapolation": extrapolation,
    }
    if step == "adaptive" and extrapolation == "none":
        overrides["coupling.rtol"] = 1e-2  # held inputs: first order, a looser tolerance
    c, py = (_run(overrides, kernel, monkeypatch) for kernel in (True, False))
    assert c.complete and py.complete
    assert c.result.steps_done == py.result.steps_done
    assert c.result.steps_rejected == py.result.steps_rejected
    assert c.frame.to_numpy().tobytes() == py.frame.to_numpy().tobytes()


def test_a_failing_fmu_stops_both_loops_with_the_same_message(native_fmus, monkeypatch):
    """A closure law read in the deviation formulation drives the shaft into the air gap: the
    native Shafting returns Discard from doStep (at 6.83 s), in the C loop as in Python."""
    overrides = {
        "fmus.kind": "native",
        "scenario.formulation": "deviation",
        "scenario.stop_at_standstill": False,
        "scenario.end_time": 8.0,
    }
    monkeypatch.setattr(algorithms.CouplingAlgorithm, "use_kernel", True)
    runs = [run_scenario(CLOSURE, overrides, write=False, plots=False)]
    monkeypatch.setattr(algorithms.CouplingAlgorithm, "use_kernel", False)
    runs.append(run_scenario(CLOSURE, overrides, write=False, plots=False))
    assert not runs[0].complete and not runs[1].complete
    assert isinstance(runs[0].result.error, FMUError)
    assert runs[0].error == runs[1].error and "Shafting" in runs[0].error
    assert "fmi2DoStep returned discard" in runs[0].error
    assert runs[0].frame.to_numpy().tobytes() == runs[1].frame.to_numpy().tobytes()


def test_an_adapter_of_ones_own_runs_in_python(native_fmus):
    from hydrocosim.cosim.fmu_simulator import FMUSimulator

    class Logged(FMUSimulator):
        def read_outputs(self):
            super().read_outputs()

    scenario = load_scenario(LOAD, {"fmus.kind": "native", **SHORT})
    execution = build_execution(scenario, LOAD, native_fmus, factory=Logged)
    assert execution.run().complete
    assert execution.algorithm._kernel is None
