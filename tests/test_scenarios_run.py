"""Every bundled scenario runs on the real FMUs with both coupling schemes (shortened), a copy
of an FMU gives identical results, and the co-simulation converges to the monolithic model."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from hydrocosim.errors import ModelError, ScenarioError
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.suite import discover

ROOT = Path(__file__).resolve().parents[1] / "scenarios"
FILES = discover(ROOT)
SHORT = 1.0
"""Shortened end time [s] (a load step at 20 s is then not reached: it is tested below)."""


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_scenario_runs(built_fmus, path, scheme):
    out = run_scenario(
        path,
        {"scenario.end_time": SHORT, "coupling.scheme": scheme},
        write=False,
        fmu_paths=built_fmus,
    )
    assert out.result.complete, out.result.message
    frame = out.result.frame
    steps = round(SHORT / out.scenario.coupling.step)
    assert frame["time"].iloc[-1] == SHORT and len(frame) == steps + 1
    assert np.isfinite(frame.to_numpy()).all()
    rated = 1.0 if out.scenario.scenario.formulation == "per-unit" else 0.0
    speeds = [c for c in frame.columns if c.endswith("Shafting.speed")]  # a plant: every unit's
    assert speeds and all(frame[c].iloc[0] == pytest.approx(rated) for c in speeds)
    assert 1e-4 < out.summary["rotor_amplitude_max"] < 1.0  # mm: on the rated orbit


def test_load_step_with_both_schemes_and_extrapolation(built_fmus):
    path = ROOT / "load" / "decrease-5.toml"
    speeds = []
    for scheme, extrapolation in (
        ("jacobi", "none"),
        ("gauss-seidel", "none"),
        ("jacobi", "linear"),
        ("gauss-seidel", "linear"),
    ):
        out = run_scenario(
            path,
            {
                "scenario.end_time": 23.0,
                "coupling.scheme": scheme,
                "coupling.extrapolation": extrapolation,
            },
            write=False,
            fmu_paths=built_fmus,
        )
        assert out.result.complete
        speeds.append(out.summary["speed_max"])
    assert min(speeds) > 0.0  # a load decrease speeds the unit up
    assert max(speeds) - min(speeds) < 1e-2 * max(speeds)  # same physics, O(dt) apart


def test_copy_of_an_fmu_gives_identical_results(built_fmus, tmp_path):
    paths = built_fmus
    copy = tmp_path / "copies" / "PT.fmu"
    copy.parent.mkdir()
    shutil.copy2(paths["PenstockTurbine"], copy)
    original = (ROOT / "closure" / "fit5" / "case-1.1.toml").read_text()
    scenario = tmp_path / "case.toml"
    scenario.write_text(
        original.replace("[coupling]", '[fmus]\nPenstockTurbine = "copies/PT.fmu"\n\n[coupling]', 1)
    )
    overrides = {"scenario.end_time": 2.0}
    a = run_scenario(
        ROOT / "closure" / "fit5" / "case-1.1.toml", overrides, write=False, fmu_paths=paths
    )
    b = run_scenario(scenario, overrides, write=False, fmu_paths=paths)
    assert b.scenario.fmus.files() == {"PenstockTurbine": "copies/PT.fmu"}
    assert a.result.frame.to_numpy().tobytes() == b.result.frame.to_numpy().tobytes()


def test_missing_fmu_copy_is_bad_input(built_fmus, tmp_path):
    text = (
        (ROOT / "load" / "steady.toml")
        .read_text()
        .replace("[coupling]", '[fmus]\nShafting = "missing.fmu"\n\n[coupling]', 1)
    )
    (tmp_path / "s.toml").write_text(text)
    expected = r"fmus\.Shafting: expected a kind \(pythonfmu, native\) or an existing FMU file"
    with pytest.raises(ScenarioError, match=expected):
        run_scenario(tmp_path / "s.toml", write=False, fmu_paths=built_fmus)


def test_parameters_are_checked_against_the_fmus(built_fmus):
    path = ROOT / "load" / "steady.toml"
    fm = built_fmus
    with pytest.raises(ScenarioError, match=r"parameters\.T_x: expected a parameter of the FMUs"):
        run_scenario(path, {"parameters.T_x": 1.0}, write=False, fmu_paths=fm)
    with pytest.raises(ScenarioError, match=r"parameters.formulation: set through \[scenario\]"):
        run_scenario(path, {"parameters.formulation": 1.0}, write=False, fmu_paths=fm)
    with pytest.raises(ScenarioError, match=r"parameters\.start_on_rated_orbit: expected true"):
        run_scenario(path, {"parameters.start_on_rated_orbit": 1.0}, write=False, fmu_paths=fm)
    # a non-catalogue FMU parameter is passed to the FMUs that have it
    out = run_scenario(
        path, {"parameters.substep": 0.0025, "scenario.end_time": 0.1}, write=False, fmu_paths=fm
    )
    assert out.result.complete


def test_not_an_fmu_is_bad_input(built_fmus, tmp_path):
    fake = tmp_path / "fake.fmu"
    fake.write_bytes(b"not a zip")
    fm = {**built_fmus, "Shafting": fake}
    with pytest.raises(ModelError, match="cannot read the model description"):
        run_scenario(ROOT / "load" / "steady.toml", write=False, fmu_paths=fm)


def test_fmu_discard_stops_the_run_and_keeps_the_last_good_step(built_fmus):
    # past standstill after a full closure the oil film turns into negative damping and the
    # orbit grows into the seal clearance or the air gap, where the models are singular
    out = run_scenario(
        ROOT / "closure" / "fit5" / "case-1.2.toml",
        {"scenario.stop_at_standstill": False},
        write=False,
        fmu_paths=built_fmus,
    )
    assert not out.result.complete
    err = out.result.error
    assert err.block == "Shafting" and err.status == "discard"
    assert "eccentricity" in str(err)  # seal clearance or air gap
    assert f"FMU Shafting at t = {err.time:.6g} s: fmi2DoStep returned discard" in str(err)
    assert "FMU log:" in str(err)
    assert out.result.frame["time"].iloc[-1] == pytest.approx(err.time)
    assert np.isfinite(out.result.frame.to_numpy()).all()
    assert out.summary["complete"] is False and out.summary["error"] == str(err)


def test_fmu_failing_in_initialisation_is_a_run_failure_without_results(built_fmus):
    # a seal clearance below the rated orbit: the Shafting FMU cannot initialise
    out = run_scenario(
        ROOT / "load" / "steady.toml",
        {"parameters.c_s": 2.0e-4, "scenario.end_time": 1.0},
        write=False,
        fmu_paths=built_fmus,
    )
    assert not out.result.complete and out.result.error.block == "Shafting"
    assert out.result.error.status in ("error", "fatal")
    assert len(out.result.frame) == 0
    # the interpreter survives the failed FMU (it stays loaded, see FMUSimulator.close)
    import gc

    gc.collect()


def test_cosimulation_converges_to_the_monolithic_solution(built_fmus):
    from hydrocosim.fmus.physics import coupled
    from hydrocosim.fmus.physics.governor import ClosureLaw
    from hydrocosim.fmus.physics.parameters import parameter_values

    law = ClosureLaw.from_points([(0, 1), (4, 0.7), (20, 0)])
    system = coupled.CoupledSystem(
        parameter_values("fit5"), "per-unit", "law", law, lambda t: 0.0
    )  # M_g = 0: 100 % load rejection at t = 0
    t = np.array([k * 0.02 for k in range(501)])  # the co-simulation's output grid
    ref = coupled.solve_monolithic(system, 10.0, t)
    errors = {}
    for step, extrapolation in ((0.02, "none"), (0.01, "none"), (0.01, "linear")):
        out = run_scenario(
            ROOT / "closure" / "fit5" / "case-1.1.toml",
            {
                "scenario.end_time": 10.0,
                "coupling.step": step,
                "output.interval": 0.02,
                "coupling.extrapolation": extrapolation,
            },
            write=False,
            fmu_paths=built_fmus,
        )
        f = out.result.frame
        assert np.allclose(f["time"].to_numpy(), t, rtol=0.0, atol=1e-12)
        errors[(step, extrapolation)] = max(
            np.max(np.abs(f["Shafting.speed"].to_numpy() - ref["Shafting.speed"])),
            np.max(np.abs(f["PenstockTurbine.head"].to_numpy() - ref["PenstockTurbine.head"])),
        )
    assert errors[(0.01, "none")] < 5e-3
    assert 1.6 < errors[(0.02, "none")] / errors[(0.01, "none")] < 2.4  # first order
    assert errors[(0.01, "linear")] < 0.2 * errors[(0.01, "none")]
