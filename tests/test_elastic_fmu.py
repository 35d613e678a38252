"""The ElasticPenstockTurbine FMU: the PenstockTurbine interface, swapped in by ``waterway =
"elastic"`` with nothing else changed; coupled runs through the master, rated steady state,
the surge-tank stop and the Courant check reaching the user, parameter ownership, the
monolithic refusal, SSP export, FMI 3.0, and the suite's rigid-vs-elastic table."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from hydrocosim.cosim.connections import check_interface
from hydrocosim.cosim.model import read_model_info
from hydrocosim.errors import ModelError, ScenarioError
from hydrocosim.fmus.interface import FORMULATION
from hydrocosim.fmus.physics.parameters import catalogue
from hydrocosim.unit.interface import UNIT_INTERFACE
from hydrocosim.unit.runner import block_parameters, run_scenario
from hydrocosim.unit.scenario import load_scenario
from hydrocosim.unit.suite import waterway_table

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
CASE_11 = SCENARIOS / "closure" / "fit5" / "case-1.1.toml"
ELASTIC = {"fmus.waterway": "elastic"}


def test_fmu_validates_and_declares_the_penstock_turbine_interface(built_fmus):
    path = built_fmus["ElasticPenstockTurbine"]
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    rigid = read_model_description(str(built_fmus["PenstockTurbine"]))
    assert md.modelName == "ElasticPenstockTurbine" and md.coSimulation is not None
    v = {x.name: x for x in md.modelVariables}
    r = {x.name: x for x in rigid.modelVariables}
    # every variable of the rigid FMU, with its causality, unit and (for inputs and outputs)
    # description; the only extra outputs are the surge tank's level and the inlet's flow
    for name, var in r.items():
        assert (v[name].causality, v[name].unit) == (var.causality, var.unit), name
        if var.causality in ("input", "output"):
            assert v[name].description == var.description
    ins = {n for n, x in v.items() if x.causality == "input"}
    outs = {n for n, x in v.items() if x.causality == "output"}
    assert ins == {n for n, x in r.items() if x.causality == "input"}
    assert outs - {n for n, x in r.items() if x.causality == "output"} == {
        "tank_level",
        "inlet_flow",
    }
    for p in catalogue().values():
        if p.block in ("PenstockTurbine", "ElasticPenstockTurbine"):
            assert v[p.name].causality == "parameter" and v[p.name].unit == p.unit, p.name
            assert float(v[p.name].start) == p.value
    assert v["surge_tank"].type == "Boolean" and v["moc_step"].unit == "s"
    # the master's interface check of the PenstockTurbine place passes
    models = {
        b: read_model_info(built_fmus[b]) for b in ("PenstockTurbine", "GovernorServo", "Shafting")
    }
    models["PenstockTurbine"] = read_model_info(path)
    check_interface(models, UNIT_INTERFACE)
    with zipfile.ZipFile(path) as zf:
        assert zf.read("resources/slavemodule.txt").decode().strip()


def test_parameters_reach_the_elastic_fmu_and_only_it(built_fmus):
    scenario = load_scenario(CASE_11, ELASTIC)
    models = {b: read_model_info(built_fmus[b]) for b in ("GovernorServo", "Shafting")}
    models["PenstockTurbine"] = read_model_info(built_fmus["ElasticPenstockTurbine"])
    params = block_parameters(scenario, models, CASE_11)
    assert params["PenstockTurbine"]["T_w"] == 2.0
    assert params["PenstockTurbine"]["L_p"] == 300.0 and params["PenstockTurbine"]["N_p"] == 25
    assert "L_p" not in params["Shafting"] and "L_p" not in params["GovernorServo"]
    rigid = load_scenario(CASE_11)
    models["PenstockTurbine"] = read_model_info(built_fmus["PenstockTurbine"])
    assert "L_p" not in block_parameters(rigid, models, CASE_11)["PenstockTurbine"]
    # the elastic waterway with a rigid FMU in its place is refused, not run rigid
    with pytest.raises(ModelError, match="lacks catalogue parameters L_p, a_p"):
        block_parameters(scenario, models, CASE_11)


def test_closure_law_runs_through_the_master_with_the_elastic_penstock(built_fmus):
    rigid = run_scenario(CASE_11, fmu_paths=built_fmus, write=False)
    elastic = run_scenario(CASE_11, ELASTIC, fmu_paths=built_fmus, write=False)
    assert rigid.complete and elastic.complete
    assert "PenstockTurbine.tank_level" in elastic.frame.columns  # the elastic FMU ran
    assert "PenstockTurbine.tank_level" not in rigid.frame.columns
    s_r, s_e = rigid.summary, elastic.summary
    assert (s_r["waterway"], s_e["waterway"]) == ("rigid", "elastic")
    # T_w = 2 s, 2L/a = 0.5 s << closure: close to the rigid column, not identical to it
    assert s_e["head_max"] == pytest.approx(s_r["head_max"], abs=0.01)
    assert s_e["speed_max"] == pytest.approx(s_r["speed_max"], abs=0.01)
    assert s_e["head_max"] != s_r["head_max"]
    assert s_e["head_max_time"] == pytest.approx(4.0, abs=0.05)
    table = waterway_table([s_r, s_e])
    assert list(table["case"]) == ["1.1"] and list(table["set"]) == ["fit5"]
    assert table["d_head_pp"].iloc[0] == pytest.approx(100 * (s_e["head_max"] - s_r["head_max"]))


@pytest.mark.parametrize("surge_tank", [False, True])
@pytest.mark.parametrize(("formulation", "rated"), [("deviation", 0.0), ("per-unit", 1.0)])
def test_rated_steady_state_is_steady_in_the_fmu_alone(built_fmus, formulation, rated, surge_tank):
    res = simulate_fmu(
        str(built_fmus["ElasticPenstockTurbine"]),
        stop_time=3.0,
        step_size=0.01,
        output_interval=0.01,
        start_values={
            "formulation": FORMULATION.value(formulation),
            "speed": rated,
            "opening": rated,
            "surge_tank": surge_tank,
        },
        output=["torque", "flow", "head", "tank_level"],
    )
    for name in ("torque", "flow", "head"):
        assert np.max(np.abs(res[name] - rated)) < 1e-12, name
    assert np.ptp(res["tank_level"]) < 1e-12


@pytest.mark.parametrize("surge_tank", [False, True])
def test_rated_steady_state_of_the_unit_is_that_of_the_rigid_unit(built_fmus, surge_tank):
    """Coupled, the rated orbit's small residuals (about 1e-6, docs/model.md, Initial state) move
    the unit a little; the elastic waterway follows the rigid one there."""
    steady = SCENARIOS / "load" / "steady.toml"
    end = {"scenario.end_time": 3.0}
    overrides = {**ELASTIC, **end, "parameters.surge_tank": surge_tank}
    elastic = run_scenario(steady, overrides, fmu_paths=built_fmus, write=False)
    rigid = run_scenario(steady, end, fmu_paths=built_fmus, write=False)
    assert elastic.complete and rigid.complete
    for col in ("PenstockTurbine.head", "PenstockTurbine.flow", "PenstockTurbine.torque"):
        e, r = elastic.frame[col].to_numpy(), rigid.frame[col].to_numpy()
        assert np.max(np.abs(e)) < 1e-5 and np.max(np.abs(e - r)) < 5e-6, col
    assert np.ptp(elastic.frame["PenstockTurbine.tank_level"].to_numpy()) < 1e-5


def test_surge_tank_overflow_stops_the_run_naming_time_and_level(built_fmus):
    overrides = {
        **ELASTIC,
        "parameters.surge_tank": True,
        "parameters.A_s": 20.0,
        "parameters.z_max": 63.0,
    }
    out = run_scenario(CASE_11, overrides, fmu_paths=built_fmus, write=False)
    assert not out.complete
    err = out.result.error
    assert err.block == "PenstockTurbine" and err.status == "discard"
    msg = str(err)
    assert "ElasticPenstockTurbine: surge tank overflows at t = " in msg
    assert "above the overflow level z_max = 63 m" in msg
    level = out.frame["PenstockTurbine.tank_level"].to_numpy()
    assert level.max() <= 63.0 and np.all(np.isfinite(level))  # never past the limit


def test_courant_check_reaches_the_user(built_fmus):
    """Refused when the scenario is read (the elastic model's own check, before any FMU)."""
    with pytest.raises(ScenarioError) as info:
        run_scenario(CASE_11, {**ELASTIC, "parameters.moc_step": 0.011}, fmu_paths=built_fmus,
                     write=False)  # fmt: skip
    assert info.value.field == "parameters.moc_step"
    assert "Courant number a_p*moc_step*N_p/L_p = 1.1 must be 1" in str(info.value)


def test_monolithic_reference_refuses_the_elastic_waterway():
    from hydrocosim.unit.steps import run_study

    with pytest.raises(ScenarioError, match=r"fmus\.waterway: the monolithic reference has the"):
        run_scenario(CASE_11, ELASTIC, monolithic=True, write=False)
    # the step study compares with the monolithic reference: refused the same way
    with pytest.raises(ScenarioError, match=r"fmus\.waterway: the monolithic reference has the"):
        run_study(CASE_11, [0.01], ["jacobi"], overrides=ELASTIC)


def test_python_api_takes_the_waterway_and_the_tank_by_keyword(built_fmus):
    import hydrocosim

    out = hydrocosim.run(
        CASE_11, waterway="elastic", surge_tank=True, k_s=1.7e-3, end_time=2.0,
        fmu_paths=built_fmus,
    )  # fmt: skip
    assert out.complete and out.summary["waterway"] == "elastic"
    level = out.frame["PenstockTurbine.tank_level"].to_numpy()
    assert level[-1] > level[0]  # the closure sends the tunnel's flow into the tank


def test_ssp_export_carries_the_elastic_geometry(built_fmus, tmp_path):
    from hydrocosim.interop.ssp import export_ssp

    out = export_ssp(CASE_11, tmp_path / "elastic.ssp", ELASTIC, fmu_paths=built_fmus)
    with zipfile.ZipFile(out) as zf:
        names = zf.namelist()
        ssv = zf.read("resources/PenstockTurbine.ssv").decode()
        fmu = zf.read("resources/PenstockTurbine.fmu")
    assert 'name="L_p"' in ssv and 'name="T_w"' in ssv
    assert fmu == Path(built_fmus["ElasticPenstockTurbine"]).read_bytes()
    assert "resources/PenstockTurbine.fmu" in names


def test_fmi3_elastic_fmu_gives_the_fmi2_numbers(built_fmus, built_fmus3):
    fmi3 = built_fmus3
    md = read_model_description(str(fmi3["ElasticPenstockTurbine"]))
    assert md.fmiVersion == "3.0" and md.modelName == "ElasticPenstockTurbine"
    overrides = {**ELASTIC, "scenario.end_time": 6.0}
    ref = run_scenario(CASE_11, overrides, fmu_paths=built_fmus, write=False).frame
    mixed = {**built_fmus, "ElasticPenstockTurbine": fmi3["ElasticPenstockTurbine"]}
    got = run_scenario(CASE_11, overrides, fmu_paths=mixed, write=False).frame
    assert list(got.columns) == list(ref.columns)
    assert np.array_equal(got.to_numpy(), ref.to_numpy())


def _summary(case, waterway, speed, head, set_name="fit5", formulation="per-unit"):
    return {
        "case": case,
        "parameter_set": set_name,
        "formulation": formulation,
        "waterway": waterway,
        "speed_max": speed,
        "head_max": head,
        "guarantee_resolution": 0.01,
        "guarantee_pass": head - 1.0 < 0.305,
        "complete": True,
    }


def test_waterway_table_pairs_cases_and_flags_the_resolution():
    summaries = [
        _summary("1.1", "rigid", 1.50, 1.3004),
        _summary("1.1", "elastic", 1.503, 1.3096, set_name="fit5-elastic"),
        _summary("1.2", "rigid", 1.40, 1.20),
        _summary("1.2", "elastic", 1.40, 1.2120),
        _summary("1.3", "rigid", 1.30, 1.20),  # no elastic partner: not in the table
        _summary("1.1", "elastic", 1.6, 1.4, set_name="table1-elastic"),  # another set
        _summary("load-5", "rigid", 0.004, 0.0678, "table1", "deviation"),
        _summary("load-5", "elastic", 0.004, 0.0578, "table1-elastic", "deviation"),
    ]
    t = waterway_table(summaries).set_index("case")
    assert list(t.index) == ["1.1", "1.2", "load-5"]
    row = t.loc["1.1"]
    assert row["set"] == "fit5"
    assert row["head_rise_rigid_%"] == pytest.approx(30.04)
    assert row["d_head_pp"] == pytest.approx(0.92) and row["d_speed_pp"] == pytest.approx(0.3)
    # 0.92 pp is below the resolution, but 30.04 % rounds to 30 and 30.96 % to 31
    assert row["difference_exceeds_resolution"] == "no" and row["rounded_rises_differ"] == "head"
    assert (row["verdict_rigid"], row["verdict_elastic"]) == ("pass", "FAIL")
    assert t.loc["1.2", "difference_exceeds_resolution"] == "head"
    assert t.loc["load-5", "d_head_pp"] == pytest.approx(-1.0)
    assert waterway_table(summaries[:1] + summaries[2:3]).empty


def test_suite_of_two_folders_prints_the_rigid_against_elastic_table(tmp_path, capsys):
    import shutil

    from hydrocosim import cli

    rigid, elastic = tmp_path / "rigid", tmp_path / "elastic"
    rigid.mkdir()
    elastic.mkdir()
    shutil.copy(CASE_11, rigid / "case-1.1.toml")
    shutil.copy(SCENARIOS / "elastic" / "closure" / "case-1.1.toml", elastic / "case-1.1.toml")
    out = tmp_path / "res"
    argv = ["suite", str(rigid), str(elastic), "--end", "6", "--out", str(out)]
    code = cli.main([*argv, "--no-progress", "--no-plots"])
    assert code == 0
    stdout = capsys.readouterr().out
    assert "Rigid against elastic waterway" in stdout
    # the results tree mirrors the scenario folders, elastic runs marked -elastic
    assert (out / "rigid" / "case-1.1" / "summary.json").is_file()
    assert (out / "elastic" / "case-1.1-elastic" / "summary.json").is_file()
    table = (out / "suite" / "waterways.csv").read_text().splitlines()
    assert table[0].startswith("case,set,speed_rise_rigid_%") and table[1].startswith("1.1,fit5,")
    # the existing tables are unchanged in form
    assert (out / "suite" / "closure.csv").read_text().startswith("case,set,X_max,X_paper")


def test_waterway_elastic_on_a_rigid_file_writes_its_own_folder(built_fmus, tmp_path):
    from hydrocosim.unit.result_paths import default_out_dir

    rigid, elastic = load_scenario(CASE_11), load_scenario(CASE_11, ELASTIC)
    fit5 = tmp_path / "closure" / "fit5"
    assert default_out_dir(rigid, CASE_11, tmp_path) == fit5 / "case-1.1"
    assert default_out_dir(elastic, CASE_11, tmp_path) == fit5 / "case-1.1-elastic"
    bundled = SCENARIOS / "elastic" / "closure" / "case-1.1.toml"
    assert default_out_dir(load_scenario(bundled), bundled, tmp_path) == (
        tmp_path / "elastic" / "closure" / "case-1.1-elastic"
    )
