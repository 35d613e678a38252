"""The master's hot loop made cheaper without changing results — partial reads of the
outputs another block takes, fmpy's ctypes functions called directly, a cheaper NaN check, the
observer's slice copies, and the FMU shells' batched get/set of reals."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from orchestrator_mocks import oscillator

from hydrocosim.cosim.algorithms import check_outputs_finite
from hydrocosim.cosim.connections import VariableRef
from hydrocosim.cosim.observers import TimeSeriesObserver
from hydrocosim.cosim.simulators import FMUSimulator
from hydrocosim.errors import FMUError
from hydrocosim.unit.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
LOAD = ROOT / "scenarios/load/decrease-5.toml"
SHORT = {"scenario.end_time": 0.6, "load.changes": [{"time": 0.3, "value": -0.05}]}


class FullReads(FMUSimulator):
    """The adapter as it was: every read gets every output."""

    def output_reader(self, indices):
        return self.read_outputs


class WrappedCalls(FullReads):
    """... and every call goes through fmpy's per-call wrapper."""

    def _fast_functions(self):
        return None


@pytest.mark.parametrize(
    ("scheme", "extrapolation"),
    [
        ("jacobi", "none"),
        ("jacobi", "linear"),
        ("gauss-seidel", "none"),
        ("gauss-seidel", "linear"),
    ],
)
def test_partial_reads_and_direct_calls_give_bit_identical_results(
    built_fmus, scheme, extrapolation
):
    paths = built_fmus
    overrides = {**SHORT, "coupling.scheme": scheme, "coupling.extrapolation": extrapolation}
    frames = [
        run_scenario(
            LOAD, overrides, write=False, plots=False, fmu_paths=paths, factory=cls
        ).result.frame.to_numpy()
        for cls in (FMUSimulator, FullReads, WrappedCalls)
    ]
    assert frames[0].tobytes() == frames[1].tobytes() == frames[2].tobytes()


def test_output_reader_refreshes_only_the_chosen_outputs(built_fmus):
    paths = built_fmus
    sim = FMUSimulator("Shafting", paths["Shafting"])
    outputs = [n for n in sim.model.names("output") if sim.model.variables[n].is_real]
    sim.bind([n for n in sim.model.names("input")], outputs)
    try:
        sim.setup(0.0, 1.0, {})
        sim.exit_initialization()
        sim.read_outputs()
        full = sim.outputs.copy()
        i, j = sim.output_index("speed"), sim.output_index("x1")
        read = sim.output_reader([j, i])
        assert sim.output_reader(range(len(outputs))) == sim.read_outputs
        sim.outputs[:] = -7.0
        read()
        expected = np.full(len(outputs), -7.0)
        expected[[i, j]] = full[[i, j]]
        assert sim.outputs.tobytes() == expected.tobytes()
    finally:
        sim.close()


@pytest.mark.parametrize(
    ("slot", "function"), [(0, "fmi2GetReal"), (1, "fmi2SetReal"), (2, "fmi2DoStep")]
)
def test_direct_calls_fail_like_fmpy(built_fmus, slot, function):
    paths = built_fmus
    sim = FMUSimulator("PenstockTurbine", paths["PenstockTurbine"])
    sim.bind(["speed", "opening"], ["torque", "flow", "head"])
    try:
        sim.setup(0.0, 1.0, {})
        sim.exit_initialization()
        assert sim._fast is not None
        fast = list(sim._fast)
        fast[slot] = lambda *args: 3  # fmi2Error
        sim._fast = tuple(fast)
        action = {0: sim.read_outputs, 1: sim.write_inputs, 2: lambda: sim.do_step(0.0, 0.01)}[slot]
        with pytest.raises(FMUError) as info:
            action()
        assert info.value.status == "error"
        assert info.value.reason.startswith(f"{function} returned error")
        sim._fast = tuple([*fast[:slot], lambda *args: 1, *fast[slot + 1 :]])  # Warning is OK
        action()
    finally:
        sim._worst = 0
        sim.close()


def test_nan_check_finds_nan_and_inf_and_ignores_an_overflowing_sum():
    sims = oscillator()
    sim = next(iter(sims.values()))
    sim.bind([n for n in sim.model.names("input")], sim.model.names("output"))
    n = len(sim.outputs)
    sim.outputs[:] = 1.7e308  # finite, but their sum overflows
    check_outputs_finite(sim, 0.0)
    for bad in (math.nan, math.inf, -math.inf):
        sim.outputs[:] = 1.0
        sim.outputs[n - 1] = bad
        with pytest.raises(FMUError) as info:
            check_outputs_finite(sim, 0.5)
        assert info.value.variable == sim.output_names[n - 1] and info.value.time == 0.5


def test_observer_records_outputs_in_any_order():
    sims = oscillator(extra_outputs=True)
    for s in sims.values():
        s.bind([n for n in s.model.names("input")], s.model.names("output"))
    name, sim = next(iter(sims.items()))
    chosen = list(reversed(sim.output_names))
    obs = TimeSeriesObserver([VariableRef(name, v) for v in chosen])
    obs.setup(sims, 2)
    everything = TimeSeriesObserver()
    everything.setup(sims, 2)
    for k in range(3):
        sim.outputs[:] = np.arange(len(sim.outputs)) + 10.0 * k
        obs.observe(k, 0.1 * k)
        everything.observe(k, 0.1 * k)
    data, full = obs.to_frame(), everything.to_frame()
    for v in chosen:
        assert data[f"{name}.{v}"].tolist() == full[f"{name}.{v}"].tolist()
    assert full[f"{name}.{sim.output_names[0]}"].tolist() == [0.0, 10.0, 20.0]


def test_shell_get_and_set_real_keep_pythonfmu_behaviour():
    sys.path.insert(0, str(ROOT / "fmus" / "slaves"))
    try:
        from hydrocosim_penstock_turbine import PenstockTurbine
    finally:
        sys.path.pop(0)
    from pythonfmu import Fmi2Slave

    slave = PenstockTurbine(instance_name="p")
    vr = {v.name: ref for ref, v in slave.vars.items()}
    slave.set_real([vr["speed"], vr["opening"]], [0.01, -0.02])
    assert (slave.speed, slave.opening) == (0.01, -0.02)
    outs = [vr["torque"], vr["flow"], vr["head"]]
    assert slave.get_real(outs) == Fmi2Slave.get_real(slave, outs)
    with pytest.raises(TypeError, match="not of type Real"):
        slave.get_real([vr["formulation"]])
    with pytest.raises(TypeError, match="not of type Real"):
        slave.set_real([vr["formulation"]], [1.0])
