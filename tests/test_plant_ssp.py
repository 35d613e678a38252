"""SSP packages of a plant (docs/plant.md, docs/interop.md): the package validates against the
SSP schema, holds each FMU once, runs in the master to the bit of the plant's own run, and runs
unchanged in libcosim and ecos."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from interop_support import max_abs_diff, require_ecos, require_libcosim

from hydrocosim.interop.run import run_ssp, ssp_execution
from hydrocosim.interop.ssp import export_ssp, extract_fmus, read_ssp, ssp_temp_dir
from hydrocosim.interop.tools import LaggedJacobiAlgorithm, run_ecos, run_libcosim
from hydrocosim.unit.runner import run_scenario

PLANT = """[scenario]
case = "ssp-plant"
formulation = "per-unit"
parameter_set = "fit5"
end_time = 2.0
stop_at_standstill = true

[coupling]
step = 0.01
scheme = "gauss-seidel"
extrapolation = "linear"

[parameters]
k_s = 1.7e-3

[load]
initial = 1.0

[waterway]

[[units]]
load = { initial = 0.0 }
governor = { mode = "law", law = [[0.0, 1.0], [4.0, 0.7], [20.0, 0.0]] }

[[units]]
load = { initial = 1.0, changes = [{ time = 0.5, value = 0.9 }] }

[[units]]
"""
COLUMNS = [
    f"{unit}.{name}"
    for unit in ("unit1", "unit2", "unit3")
    for name in ("Shafting.speed", "Shafting.x1", "PenstockTurbine.head")
] + ["Waterway.tank_level", "Waterway.manifold_head"]


@pytest.fixture(scope="module")
def package(tmp_path_factory, native_fmus):
    tmp = tmp_path_factory.mktemp("plant_ssp")
    scenario = tmp / "plant.toml"
    scenario.write_text(PLANT)
    return scenario, export_ssp(scenario, tmp / "plant.ssp", fmu_paths=native_fmus)


def test_package_validates_holds_each_fmu_once_and_round_trips(package):
    from fmpy.ssp.ssd import read_ssd

    _, ssp = package
    ssd = read_ssd(str(ssp))  # against the SSP 1.0 schema
    names = {e.name for e in ssd.system.elements}
    assert names == {  # identifiers, as tools such as OMSimulator want them
        "Waterway",
        "unit2_LoadSchedule",
        *(
            f"unit{k}_{b}"
            for k in (1, 2, 3)
            for b in ("PenstockTurbine", "GovernorServo", "Shafting")
        ),
    }
    members = zipfile.ZipFile(ssp).namelist()
    fmus = sorted(m for m in members if m.endswith(".fmu"))
    assert fmus == [
        f"resources/{n}.fmu"
        for n in sorted(
            ["GovernorServo", "LoadSchedule", "PenstockTurbine", "Shafting", "Waterway"]
        )
    ]
    system = read_ssp(ssp)
    assert system.coupling["order"][0] == "Waterway"
    assert system.master_inputs == [("unit2_LoadSchedule", "unit2_Shafting.load_torque")]
    assert system.components["unit3_Shafting"].parameters["load_torque"] == 1.0
    assert system.components["Waterway"].parameters["outlets"] == 3


def test_master_runs_the_package_as_the_plant_to_the_bit(package, native_fmus):
    scenario, ssp = package
    direct = run_scenario(scenario, write=False, fmu_paths=native_fmus)
    packaged = run_ssp(ssp, write=False)
    assert packaged.complete
    for c in direct.frame.columns:
        assert np.array_equal(direct.frame[c].to_numpy(), packaged.frame[c].to_numpy()), c
    assert packaged.summary["units"]["unit2"] == direct.summary["units"]["unit2"] | {
        "scenario": "plant.ssp"
    }


def lagged(ssp: Path):
    system = read_ssp(ssp)
    with ssp_temp_dir() as tmp:
        execution = ssp_execution(
            system, extract_fmus(ssp, tmp), LaggedJacobiAlgorithm(system.order())
        )
        return execution.run().frame


def tool_name(column: str) -> str:
    """A column of the master's run as the tools name it (components ``unit1_Shafting``)."""
    block, _, variable = column.rpartition(".")
    return f"{block.replace('.', '_')}.{variable}"


def test_libcosim_and_ecos_run_the_plant(package):
    """libcosim and ecos run the package unchanged: the master with their coupling
    (:class:`LaggedJacobiAlgorithm`) reproduces both to rounding."""
    _, ssp = package
    model = lagged(ssp)
    tools = [tool_name(c) for c in COLUMNS]
    require_libcosim()
    tool = run_libcosim(ssp, variables=tools)
    shifted = model.iloc[1:].reset_index(drop=True)  # libcosim rows are t_1 ... t_N
    assert len(tool) == 200
    for name in tools:  # the master's run of the package, its components' names
        scale = max(1.0, float(np.abs(shifted[name]).max()))
        assert max_abs_diff(tool[name], shifted[name]) <= 1e-12 * scale, name
    require_ecos()
    tool = run_ecos(ssp, variables=tools)
    refreshed = lagged_refreshed(ssp)
    for name in tools:
        scale = max(1.0, float(np.abs(refreshed[name]).max()))
        assert max_abs_diff(tool[name], refreshed[name]) <= 1e-12 * scale, name


def lagged_refreshed(ssp: Path):
    """ecos sets parameters in initialisation mode: the master's model of it (refresh)."""
    system = read_ssp(ssp)
    with ssp_temp_dir() as tmp:
        algorithm = LaggedJacobiAlgorithm(system.order(), refresh=True)
        return ssp_execution(system, extract_fmus(ssp, tmp), algorithm).run().frame
