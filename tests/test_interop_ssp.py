"""SSP export (orchestrator/ssp.py): the package validates, round-trips, runs in the master
bit-identically to the scenario, and runs unchanged in libcosim, ecos and fmpy.ssp.

The tools couple with outputs read right after each doStep (direct-feedthrough outputs one step
old); the master reproduces each tool to rounding with :class:`LaggedJacobiAlgorithm`, and the
difference to the master's own Jacobi scheme is the measured O(dt) one of docs/interop.md.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from interop_support import max_abs_diff, require_ecos, require_libcosim, short_scenario

from hydrocosim.interop.run import run_ssp, ssp_execution
from hydrocosim.interop.ssp import export_ssp, extract_fmus, read_ssp, ssp_temp_dir
from hydrocosim.interop.tools import (
    LaggedJacobiAlgorithm,
    run_ecos,
    run_fmpy_ssp,
    run_libcosim,
)
from hydrocosim.unit.runner import run_scenario

COLUMNS = ["Shafting.speed", "Shafting.x1", "Shafting.y1", "PenstockTurbine.head"]
"""Speed, orbit and head: what must agree."""


@pytest.fixture(scope="module")
def fmus(built_fmus):
    from hydrocosim.fmus.build import build_load_schedule

    folder = Path(built_fmus["Shafting"]).parent
    return {**built_fmus, "LoadSchedule": build_load_schedule(folder)}


@pytest.fixture(scope="module")
def packages(fmus, tmp_path_factory):
    """(scenario file, SSP package) of a steady, a load-step and a closure-law case, 2 s."""
    tmp = tmp_path_factory.mktemp("ssp")
    out = {}
    for kind in ("steady", "load", "closure"):
        scenario = short_scenario(tmp, kind)
        out[kind] = (scenario, export_ssp(scenario, tmp / f"{kind}.ssp", fmu_paths=fmus))
    return out


@pytest.fixture(scope="module")
def references(packages, fmus):
    """The master's Jacobi run of each scenario."""
    return {
        kind: run_scenario(s, fmu_paths=fmus, write=False).result.frame
        for kind, (s, _) in packages.items()
    }


def lagged(ssp: Path, **options):
    """The master run of the package with the tools' coupling (LaggedJacobiAlgorithm)."""
    system = read_ssp(ssp)
    with ssp_temp_dir() as tmp:
        execution = ssp_execution(
            system, extract_fmus(ssp, tmp), LaggedJacobiAlgorithm(system.order(), **options)
        )
        return execution.run().frame


def test_package_validates_against_the_ssp_schema_and_round_trips(packages):
    from fmpy.ssp.ssd import read_ssd

    _, ssp = packages["load"]
    ssd = read_ssd(str(ssp))  # validates SystemStructure.ssd against the SSP 1.0 schema
    assert {e.name for e in ssd.system.elements} == {
        "PenstockTurbine",
        "GovernorServo",
        "Shafting",
        "LoadSchedule",
    }
    names = set(zipfile.ZipFile(ssp).namelist())
    assert {
        "SystemStructure.ssd",
        "resources/Shafting.fmu",
        "resources/LoadSchedule.fmu",
        "resources/Shafting.ssv",
        "resources/LoadSchedule.ssv",
    } <= names
    system = read_ssp(ssp)
    # names that are identifiers (OMSimulator refuses a package named hydrocosim-load-5)
    assert (ssd.name, system.name, system.system_name) == (
        "hydrocosim_load_5",
        "hydrocosim_load_5",
        "HydropowerUnit",
    )
    assert all(name.isidentifier() for name in system.components)
    assert (system.start, system.stop, system.step) == (0.0, 2.0, 0.01)
    assert len(system.connections) == 8
    # no String: the changes as a count and arrays' elements (SSP 1.0 has no arrays)
    assert system.components["LoadSchedule"].parameters == {
        "initial": 0.0,
        "change_count": 1,
        "change_time[1]": 1.0,
        "change_value[1]": -0.05,
        "change_ramp[1]": 0.0,
    }
    gov = system.components["GovernorServo"].parameters
    assert (gov["formulation"], gov["mode"], gov["k_d"]) == (1, 1, 3.0)  # deviation, pid
    assert not any(
        isinstance(v, str) for c in system.components.values() for v in c.parameters.values()
    )
    assert system.scenario["scenario"]["case"] == "load-5"
    assert system.order()[0] == "LoadSchedule"


def test_constant_load_is_a_start_value_of_the_unconnected_input(packages):
    system = read_ssp(packages["closure"][1])
    assert set(system.components) == {"PenstockTurbine", "GovernorServo", "Shafting"}
    shafting = system.components["Shafting"]
    assert shafting.parameters["load_torque"] == 0.0
    assert "load_torque" not in [name for name, _, _ in shafting.connectors]
    gov = system.components["GovernorServo"].parameters
    assert (gov["mode"], gov["formulation"]) == (2, 2)  # law, per-unit
    assert gov["closure_law_points"] == 3
    assert [gov[f"closure_law_time[{i}]"] for i in (1, 2, 3)] == [0.0, 4.0, 20.0]
    assert [gov[f"closure_law_opening[{i}]"] for i in (1, 2, 3)] == [1.0, 0.7, 0.0]


@pytest.mark.parametrize("kind", ["steady", "load", "closure"])
def test_master_runs_the_package_exactly_like_the_scenario(packages, references, kind):
    out = run_ssp(packages[kind][1], write=False)
    assert out.result.complete, out.result.message
    ref = references[kind]
    for column in ref.columns:
        assert np.array_equal(out.result.frame[column].to_numpy(), ref[column].to_numpy()), column
    assert out.summary["case"] == {"steady": "steady", "load": "load-5", "closure": "1.1"}[kind]


def test_the_api_runs_a_package_as_the_command_line_does(packages, references, tmp_path):
    """``hydrocosim.run("x.ssp")`` is ``hydrocosim run x.ssp``: the master over the package's
    FMUs (the scenario's results to the bit), nothing written without ``out``, ``end_time`` the
    only override, anything else a one-line error naming the keyword before anything runs."""
    import hydrocosim
    from hydrocosim import ScenarioError

    ssp = packages["load"][1]
    out = hydrocosim.run(str(ssp))
    assert out.complete and out.out_dir is None and not out.files
    ref = references["load"]
    for column in ref.columns:
        assert np.array_equal(out.frame[column].to_numpy(), ref[column].to_numpy()), column
    assert out.summary["case"] == "load-5"
    short = hydrocosim.run(ssp, end_time=1.0, out=tmp_path / "o", plots=False)
    assert short.frame["time"].iloc[-1] == pytest.approx(1.0) and short.files
    assert np.array_equal(short.frame["Shafting.speed"], ref["Shafting.speed"][: len(short.frame)])
    with pytest.raises(ScenarioError, match=r"^keyword argument: T_w: an SSP run takes only"):
        hydrocosim.run(ssp, T_w=2.0)
    with pytest.raises(ScenarioError, match=r"load\.ssp: monolithic: expected a scenario file"):
        hydrocosim.run(ssp, monolithic=True)


def test_run_of_a_package_writes_the_plots_of_its_scenario(packages, tmp_path):
    """``hydrocosim run X.ssp`` writes what ``run`` writes for the scenario: the results and,
    for a closure law, the time series, displacement, orbit and spectrogram plots (PNG)."""
    out = run_ssp(packages["closure"][1], tmp_path / "out")
    assert out.result.complete, out.result.message
    names = {"timeseries.png", "displacements.png", "orbits.png", "spectrogram.png"}
    for name in names:
        data = (tmp_path / "out" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    assert {p.name for p in out.files.values()} >= names | {"results.csv", "results.json"}


@pytest.mark.parametrize("kind", ["steady", "load", "closure"])
def test_libcosim_runs_the_package(packages, references, kind):
    require_libcosim()
    ssp = packages[kind][1]
    tool = run_libcosim(ssp, variables=COLUMNS)
    model = lagged(ssp).iloc[1:].reset_index(drop=True)  # libcosim rows are t_1..t_N
    ref = references[kind].iloc[1:].reset_index(drop=True)
    assert np.array_equal(tool["time"].to_numpy(), ref["time"].to_numpy())
    for column in COLUMNS:
        scale = max(1.0, float(np.abs(ref[column]).max()))
        assert max_abs_diff(tool[column], model[column]) <= 1e-12 * scale, column
    # the O(dt) difference of the one-step-old feedthrough outputs (docs/interop.md)
    bound = {"steady": 1e-9, "load": 5e-5, "closure": 1e-4}[kind]
    assert max_abs_diff(tool["Shafting.speed"], ref["Shafting.speed"]) < bound


@pytest.mark.parametrize("kind", ["steady", "load", "closure"])
def test_ecos_runs_the_package(packages, references, kind):
    """ecos sets parameters after entering initialisation mode; the shells rebuild their models
    while in it, so its first step sees the per-unit torque of the closure case (X = Y = 1)."""
    require_ecos()
    ssp = packages[kind][1]
    tool = run_ecos(ssp, variables=[*COLUMNS, "Shafting.angular_acceleration"])
    model = lagged(ssp, refresh=True)
    ref = references[kind]
    for column in COLUMNS:
        scale = max(1.0, float(np.abs(ref[column]).max()))
        assert max_abs_diff(tool[column], model[column]) <= 1e-12 * scale, column
    if kind == "closure":  # T_ab dX/dt = M - M_g = 1 at t = 0 (fit5: T_ab = 8 s)
        assert tool["Shafting.angular_acceleration"].iloc[0] == pytest.approx(0.125, abs=1e-5)
    bound = {"steady": 1e-9, "load": 5e-5, "closure": 1e-4}[kind]
    assert max_abs_diff(tool["Shafting.speed"], ref["Shafting.speed"]) < bound


def test_fmpy_ssp_runs_the_steady_package(packages, references):
    ssp = packages["steady"][1]
    tool = run_fmpy_ssp(ssp)
    model = lagged(ssp, init_passes=0).iloc[1:].reset_index(drop=True)
    ref = references["steady"].iloc[1:].reset_index(drop=True)
    assert np.allclose(tool["time"], ref["time"], rtol=0, atol=1e-12)
    for column in COLUMNS:
        assert max_abs_diff(tool[column], model[column]) <= 1e-18, column
    assert max_abs_diff(tool["Shafting.speed"], ref["Shafting.speed"]) < 2e-9


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel"])
def test_load_step_with_extrapolation_runs_from_the_package_exactly_like_the_scenario(
    fmus, tmp_path, scheme
):
    """The LoadSchedule component's jump restarts the input extrapolation, and it steps after
    the blocks, as the load manipulator's value is held and restarts it in a direct run."""
    from hydrocosim import Scenario

    coupling = {"step": 0.01, "scheme": scheme, "extrapolation": "linear"}
    scenario = Scenario.load_step(-0.05, time=0.5, end_time=1.5, coupling=coupling)
    ssp = export_ssp(scenario, tmp_path / "load.ssp", fmu_paths=fmus)
    out = run_ssp(ssp, write=False)
    ref = run_scenario(scenario, fmu_paths=fmus, write=False).result.frame
    for column in COLUMNS:
        assert np.array_equal(out.result.frame[column].to_numpy(), ref[column].to_numpy()), column
