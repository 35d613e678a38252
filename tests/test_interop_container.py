"""Hosts outside hydrocosim's code run the exported packages of native FMUs, with no String
parameter to set: the FMU Container of fmu-manipulation-toolbox (the package's FMUs,
connections and parameter sets made one FMU) run in fmpy, and fmpy's own SSP runner. Each
gives the master's model of its coupling scheme (``LaggedJacobiAlgorithm``) to the bit, and so
the scenario's results to that scheme's O(dt) lag: case 1.1 is a closure (speed 1.50), the
load step a load step."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hydrocosim.interop.run import ssp_execution
from hydrocosim.interop.ssp import export_ssp, extract_fmus, read_ssp, ssp_temp_dir
from hydrocosim.interop.tools import (
    LaggedJacobiAlgorithm,
    container_first_pass,
    run_fmpy_ssp,
    run_fmu_container,
)
from hydrocosim.unit.runner import run_scenario

pytestmark = pytest.mark.extra("interop")  # the FMU Container of fmu-manipulation-toolbox

ROOT = Path(__file__).parents[1]
CASES = {
    "case 1.1": (ROOT / "scenarios/closure/fit5/case-1.1.toml", 10.0),
    "load -5 %": (ROOT / "scenarios/load/decrease-5.toml", 25.0),
}
"""The packages: the paper's case 1.1 (per-unit, closure law) and the 5 % load decrease at
20 s (a LoadSchedule component), native FMUs, FMI 2.0."""


@pytest.fixture(scope="module")
def packages(native_fmus, tmp_path_factory) -> dict[str, tuple[Path, Path, float]]:
    folder = tmp_path_factory.mktemp("packages")
    out = {}
    for name, (scenario, end) in CASES.items():
        overrides = {"fmus.kind": "native", "scenario.end_time": end}
        ssp = export_ssp(scenario, folder / f"{name.replace(' ', '_')}.ssp", overrides=overrides)
        out[name] = (ssp, scenario, end)
    return out


def _model(ssp: Path, algorithm: LaggedJacobiAlgorithm):
    with ssp_temp_dir() as tmp:
        return ssp_execution(read_ssp(ssp), extract_fmus(ssp, tmp), algorithm).run().frame


def _scenario(scenario: Path, end: float):
    return run_scenario(scenario, {"fmus.kind": "native", "scenario.end_time": end}, write=False)


def _no_strings(ssp: Path) -> None:
    values = [v for c in read_ssp(ssp).components.values() for v in c.parameters.values()]
    assert values and not any(isinstance(v, str) for v in values)


@pytest.mark.parametrize("case", list(CASES))
def test_the_fmu_container_gives_its_scheme_to_the_bit(packages, case, tmp_path):
    ssp, scenario, end = packages[case]
    _no_strings(ssp)
    system = read_ssp(ssp)
    container = run_fmu_container(ssp, tmp_path / "container")
    order = container_first_pass(system)
    assert order[-3:] == ["PenstockTurbine", "Shafting", "GovernorServo"]
    model = _model(ssp, LaggedJacobiAlgorithm(system.order(), first_pass=order))
    columns = [c for c in container.columns if c != "time"]
    assert len(columns) >= 16 and len(container) == len(model) == round(end / 0.01) + 1
    assert np.array_equal(container["time"].to_numpy(), model["time"].to_numpy())
    for column in columns:
        assert np.array_equal(container[column].to_numpy(), model[column].to_numpy()), column
    # and so the scenario, to the O(dt) lag of the tools' transfer
    reference = _scenario(scenario, end).frame
    speed, expected = container["Shafting.speed"], reference["Shafting.speed"]
    scale = max(float(np.abs(expected).max()), 1e-3)
    assert np.abs(speed.to_numpy() - expected.to_numpy()).max() < 0.02 * scale
    if case == "case 1.1":  # a closure, not a governed deviation case (speed 7e-8)
        assert speed.max() == pytest.approx(expected.max(), abs=2e-3)
        assert expected.max() == pytest.approx(1.50, abs=0.01)
    else:  # the 5 % decrease at 20 s speeds the unit up
        assert speed[speed.index < 2000].abs().max() < 1e-6 < speed.max()


@pytest.mark.parametrize("case", list(CASES))
def test_fmpy_ssp_runs_the_package_with_its_parameter_sets(packages, case):
    """fmpy.ssp starts every connector at 0.0 and adds up its time (t += dt): its scheme is
    the master's lagged Jacobi without initialisation passes, to the bit where no block reads
    the time (the load step: the LoadSchedule takes a change at t >= time - 1e-9); the closure
    law is read at the drifted times, 1e-14 off (its slope, at the kink of t = 4 s, one step
    early or late)."""
    ssp, scenario, end = packages[case]
    system = read_ssp(ssp)
    tool = run_fmpy_ssp(ssp)
    model = _model(ssp, LaggedJacobiAlgorithm(system.order(), init_passes=0))
    model = model.iloc[1:].reset_index(drop=True)  # fmpy's rows are t_1 .. t_N
    assert len(tool) == len(model) == round(end / 0.01)
    columns = [c for c in tool.columns if c in model.columns and c != "time"]
    assert len(columns) >= 16
    for column in columns:
        a, b = tool[column].to_numpy(), model[column].to_numpy()
        if case == "load -5 %":
            assert np.array_equal(a, b), column
        elif column != "GovernorServo.opening_rate":
            scale = max(float(np.abs(b).max()), 1e-3)
            assert np.abs(a - b).max() < 1e-12 * scale, column
    reference = _scenario(scenario, end).frame["Shafting.speed"].iloc[1:].to_numpy()
    speed = tool["Shafting.speed"].to_numpy()
    scale = max(float(np.abs(reference).max()), 1e-3)
    assert np.abs(speed - reference).max() < 0.05 * scale  # the tool's zero start included
