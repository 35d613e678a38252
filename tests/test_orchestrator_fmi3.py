"""The master drives FMI 3.0 co-simulation FMUs too (FMU3Slave chosen from fmiVersion).

A tiny FMI 3.0 integrator x' = gain·u is built with pythonfmu3 (skipped if not installed);
two instances coupled as the oscillator x' = y, y' = -x must give exactly the numbers of the
mock oscillator.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from extras import importorskip
from orchestrator_mocks import oscillator

from hydrocosim.cosim.algorithms import make_algorithm
from hydrocosim.cosim.connections import Connection
from hydrocosim.cosim.execution import Execution
from hydrocosim.cosim.simulators import FMUSimulator

SLAVE = """
from pythonfmu3 import Fmi3Slave, Fmi3Causality, Fmi3Variability, Float64


class Fmi3Integrator(Fmi3Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time, self.gain, self.x0, self.u, self.x = 0.0, 1.0, 0.0, 0.0, 0.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        for name in ("gain", "x0"):
            self.register_variable(Float64(name, causality=Fmi3Causality.parameter,
                                           variability=Fmi3Variability.fixed))
        self.register_variable(Float64("u", causality=Fmi3Causality.input,
                                       variability=Fmi3Variability.continuous))
        self.register_variable(Float64("x", causality=Fmi3Causality.output,
                                       variability=Fmi3Variability.continuous))

    def exit_initialization_mode(self):
        self.x = self.x0

    def do_step(self, current_time, step_size):
        self.x = self.x + step_size * self.gain * self.u
        return True
"""


@pytest.fixture(scope="module")
def fmi3_fmu(tmp_path_factory):
    importorskip("pythonfmu3", "interop")
    folder = tmp_path_factory.mktemp("fmi3")
    (folder / "fmi3integrator.py").write_text(SLAVE)
    subprocess.run(
        [sys.executable, "-m", "pythonfmu3", "build", "-f", "fmi3integrator.py"],
        cwd=folder,
        check=True,
        capture_output=True,
    )
    return folder / "Fmi3Integrator.fmu"


@pytest.mark.parametrize(
    ("scheme", "extrapolation"), [("jacobi", "none"), ("gauss-seidel", "linear")]
)
def test_fmi3_fmus_match_the_mock_oscillator(fmi3_fmu, scheme, extrapolation):
    sims = {"A": FMUSimulator("A", fmi3_fmu), "B": FMUSimulator("B", fmi3_fmu)}
    assert sims["A"].model.fmi_version == "3.0"
    conns = [Connection.parse("B.x", "A.u"), Connection.parse("A.x", "B.u")]
    result = Execution(
        sims,
        conns,
        make_algorithm(scheme, ("A", "B"), extrapolation),
        start=0.0,
        stop=1.0,
        step=0.1,
        parameters={"A": {"gain": 1.0, "x0": 1.0}, "B": {"gain": -1.0, "x0": 0.0}},
    ).run()
    assert result.complete, result.message
    mock = Execution(
        oscillator(),
        [Connection.parse("B.y", "A.y"), Connection.parse("A.x", "B.x")],
        make_algorithm(scheme, ("A", "B"), extrapolation),
        start=0.0,
        stop=1.0,
        step=0.1,
    ).run()
    assert np.array_equal(result.frame["A.x"].to_numpy(), mock.frame["A.x"].to_numpy())
    assert np.array_equal(result.frame["B.x"].to_numpy(), mock.frame["B.y"].to_numpy())
