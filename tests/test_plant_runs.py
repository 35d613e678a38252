"""Plants of several units run through the generic master (docs/plant.md): a unit alone is
today's unit to the bit, identical units on a scaled waterway are one unit, the junction
conserves the flow at every communication point, bad plant files are refused in one line, the
results, summaries and tables of a plant, and native against pythonfmu FMUs."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from hydrocosim.cli import main
from hydrocosim.errors import ScenarioError
from hydrocosim.fmus.interface import FEEDTHROUGH
from hydrocosim.unit.plant_summary import plant_table, unit_frame
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
PLANTS = SCENARIOS / "plant"
LAW = "[[0.0, 1.0], [4.0, 0.7], [20.0, 0.0]]"

HEADER = """[scenario]
case = "{case}"
formulation = "per-unit"
parameter_set = "fit5"
end_time = {end}
stop_at_standstill = true

[coupling]
step = 0.01
scheme = "gauss-seidel"
extrapolation = "linear"

[load]
initial = 1.0
"""


def plant_file(tmp_path: Path, name: str, units: list[str], waterway: str = "", end=2.0) -> Path:
    """A per-unit plant file: the units' own tables (TOML lines) after the plant's."""
    text = HEADER.format(case=name, end=end) + waterway
    for unit in units:
        text += "\n[[units]]\n" + unit + "\n"
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


REJECTED = f'load = {{ initial = 0.0 }}\ngovernor = {{ mode = "law", law = {LAW} }}'


# -- a unit alone is the unit --------------------------------------------------------------


@pytest.mark.parametrize(
    ("file", "end"),
    [("closure/fit5/case-1.1.toml", 3.0), ("load/decrease-5.toml", 21.0)],
)
@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_a_plant_of_one_unit_without_waterway_is_the_unit_bit_for_bit(
    tmp_path, built_fmus, native_fmus, file, end, kind
):
    """The unit's own file with one ``[[units]]`` table added: every column of its results is
    the unit's, under its prefix, to the bit; its summary is the unit's."""
    source = SCENARIOS / file
    plant = tmp_path / source.name
    plant.write_text(source.read_text() + "\n[[units]]\n")
    fmus = built_fmus if kind == "pythonfmu" else native_fmus
    overrides = {"scenario.end_time": end, "fmus.kind": kind}
    unit = run_scenario(source, overrides, write=False, fmu_paths=fmus)
    alone = run_scenario(plant, overrides, write=False, fmu_paths=fmus)
    assert unit.complete and alone.complete
    columns = [c for c in unit.frame.columns if c != "time"]
    assert sorted(alone.frame.columns) == sorted(["time", *(f"unit1.{c}" for c in columns)])
    for c in unit.frame.columns:
        other = c if c == "time" else f"unit1.{c}"
        assert np.array_equal(unit.frame[c].to_numpy(), alone.frame[other].to_numpy()), c
    summary = dict(alone.summary["units"]["unit1"])
    assert summary.pop("unit") == "unit1"
    # each names its own file: the plant's outside any scenarios folder, by its name
    assert summary.pop("scenario") == plant.name
    assert summary == {k: v for k, v in unit.summary.items() if k != "scenario"}


# -- symmetry and conservation -------------------------------------------------------------


def test_identical_units_on_a_scaled_waterway_behave_as_one_unit(tmp_path, native_fmus):
    """Three identical units closing by case 1.1 behind the tunnel and throttled tank scaled
    by 3 (``scale_to_units``) give the unit's response behind the unscaled waterway, to 1e-9."""
    tank = "[parameters]\nk_s = 1.7e-3\n\n[waterway]\n"
    one = plant_file(tmp_path, "one", [REJECTED], tank, end=4.0)
    three = plant_file(tmp_path, "three", [REJECTED] * 3, tank + "scale_to_units = true\n", 4.0)
    a = run_scenario(one, write=False, fmu_paths=native_fmus).frame
    b = run_scenario(three, write=False, fmu_paths=native_fmus).frame
    assert len(a) == len(b) == 401
    for column in [c for c in a.columns if c.startswith("unit1.")]:
        for unit in ("unit1", "unit2", "unit3"):
            other = unit + column[len("unit1") :]
            np.testing.assert_allclose(b[other], a[column], rtol=0, atol=1e-9, err_msg=other)
    np.testing.assert_allclose(b["Waterway.tank_level"], a["Waterway.tank_level"], atol=1e-9)
    assert float(np.ptp(a["Waterway.manifold_head"])) > 1e-3  # the waterway did act


@pytest.mark.parametrize("penstock", ["rigid", "elastic"])
def test_the_junction_conserves_the_flow_at_every_communication_point(
    tmp_path, native_fmus, penstock
):
    """Tunnel flow = tank flow + the sum of the penstock flows Q_r Q_k (the elastic
    penstock's inlet node), to 1e-12, at every communication point of a plant with one unit
    rejected and one on PID (throttled tank)."""
    fmus = f'[fmus]\nwaterway = "{penstock}"\n\n' if penstock == "elastic" else ""
    path = plant_file(
        tmp_path, "two", [REJECTED, ""], fmus + "[parameters]\nk_s = 1.7e-3\n\n[waterway]\n", 3.0
    )
    frame = run_scenario(path, write=False, fmu_paths=native_fmus).frame
    flow = "inlet_flow" if penstock == "elastic" else "flow"
    q_r = load_scenario(path).waterway_values()["Q_r"]
    outflow = np.zeros(len(frame))
    for unit in ("unit1", "unit2"):
        outflow = outflow + q_r * frame[f"{unit}.PenstockTurbine.{flow}"].to_numpy()
    tunnel = frame["Waterway.tunnel_flow"].to_numpy()
    np.testing.assert_array_equal(frame["Waterway.outflow"].to_numpy(), outflow)
    balance = tunnel - (frame["Waterway.tank_flow"].to_numpy() + outflow)
    assert np.abs(balance).max() <= 1e-12 * np.abs(tunnel).max()
    assert frame["Waterway.tank_flow"].iloc[-1] > 1.0  # the rejected unit's flow went there
    # the manifold head is what every unit's penstock took as its inlet head
    assert frame["unit2.PenstockTurbine.head"].iloc[-1] > 1.0005


# -- bad plant files -------------------------------------------------------------------------

BAD = {
    "no-units": ("[waterway]\n", [], "units: a plant needs its units"),
    "no-set": ("[waterway]\n", ["", 'parameter_set = "fit6"'], "units[2].parameter_set: expected"),
    "outlets": ("[waterway]\noutlets = 3\n", ["", ""], "waterway.outlets: expected one outlet per"),
    "turbine": (
        '[fmus]\nturbine = "characteristic"\n\n[turbine]\ncharacteristic = "francis.csv"\n'
        "\n[waterway]\n",
        ["", ""],
        "fmus.turbine: a plant's units have the surface-cluster turbine",
    ),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_plant_files_are_refused_in_one_line_before_any_fmu_starts(tmp_path, name, capsys):
    waterway, units, words = BAD[name]
    path = plant_file(tmp_path, name, units, waterway)
    started = []

    def factory(block, fmu):  # would make a simulator: it must never be called
        started.append(block)
        raise AssertionError("an FMU was loaded")

    with pytest.raises(ScenarioError) as info:
        run_scenario(path, write=False, factory=factory)
    assert words in str(info.value) and "\n" not in str(info.value) and not started
    assert main(["run", str(path), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err and str(path) in err


def test_units_on_one_waterway_share_its_rated_point(tmp_path):
    elastic = 'fmus = { waterway = "elastic" }\nparameters = { Q_r = 30.0 }'
    path = plant_file(tmp_path, "rated", ["", elastic], "[waterway]\n")
    with pytest.raises(ScenarioError, match=r"units\[2\]\.parameters\.Q_r: expected the plant's"):
        run_scenario(path, write=False)


# -- results, summary, tables ----------------------------------------------------------------


def test_a_plant_run_writes_its_units_and_waterway(tmp_path, native_fmus):
    path = plant_file(tmp_path, "written", [REJECTED, ""], "[waterway]\n", 2.0)
    out = run_scenario(path, fmu_paths=native_fmus, out_dir=tmp_path / "out")
    frame = out.frame
    for unit in ("unit1", "unit2"):
        assert f"{unit}.Shafting.speed" in frame and f"{unit}.PenstockTurbine.head" in frame
        assert (tmp_path / "out" / f"{unit}-timeseries.png").is_file()
        assert out.summary["units"][unit]["unit"] == unit
    for name in ("manifold_head", "tank_level", "tunnel_flow", "tank_flow", "outflow"):
        assert f"Waterway.{name}" in frame
    assert (tmp_path / "out" / "waterway.png").is_file()
    tank = out.summary["Waterway"]
    assert tank["tank_level_initial"] == pytest.approx(60.0, abs=1e-9)
    assert tank["tank_upsurge_m"] > 0.005 and tank["tank_level_max_time"] == 2.0
    assert "still rising" in tank["tank_level_note"]
    # unit 1's own metrics: its closure law; its neighbours on PID
    assert out.summary["units"]["unit1"]["closing_time"] == 20.0
    assert out.summary["speed_max"] == out.summary["units"]["unit1"]["speed_max"] > 1.2
    record = out.record
    assert [u["unit"] for u in record["units"]] == ["unit1", "unit2"]
    assert [u["mode"] for u in record["units"]] == ["law", "pid"]
    table = plant_table([record])
    assert list(table["unit"]) == ["unit1", "unit2"]
    assert (table["upsurge_m"] == tank["tank_upsurge_m"]).all()
    # the unit's columns without the prefix are a unit's results
    assert list(unit_frame(frame, "unit2").columns)[:2] == ["time", "PenstockTurbine.torque"]


def test_suite_writes_the_plants_table_and_json_records(tmp_path, native_fmus):
    folder = tmp_path / "plants"
    folder.mkdir()
    plant_file(folder, "a", [REJECTED, ""], "[waterway]\n", 1.0)
    code = main(
        [
            "suite",
            str(folder),
            "--fmus",
            "native",
            "--out",
            str(tmp_path / "res"),
            "--json",
            str(tmp_path / "r.json"),
            "--no-plots",
            "--no-progress",
        ]
    )
    assert code == 0
    records = json.loads((tmp_path / "r.json").read_text())
    csv = (tmp_path / "res" / "suite" / "plants.csv").read_text().splitlines()
    assert csv[0].startswith("scenario,case,units,unit,mode") and len(csv) == 3
    assert plant_table(records)["unit"].tolist() == ["unit1", "unit2"]


# -- the FMUs --------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_waterway_fmu_validates_and_declares_its_dependencies(built_fmus, native_fmus, kind):
    path = (built_fmus if kind == "pythonfmu" else native_fmus)["Waterway"]
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.modelName == "Waterway"
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == [f"flow_{k}" for k in range(1, 9)]
    for unknown in md.outputs:
        deps = sorted(v.name for v in unknown.dependencies or [])
        assert deps == sorted(FEEDTHROUGH["Waterway"][unknown.variable.name])
    penstock = read_model_description(str(path.with_name("PenstockTurbine.fmu")))
    inlet = next(v for v in penstock.modelVariables if v.name == "inlet_head")
    assert (inlet.causality, inlet.start) == ("input", "1.0")
    assert all("inlet_head" not in [d.name for d in u.dependencies or []] for u in penstock.outputs)


def test_native_plant_is_the_pythonfmu_plant(tmp_path, built_fmus, native_fmus):
    """Every column of a plant run, native against pythonfmu FMUs, within 1e-9 relative (the
    Waterway and the penstocks bit for bit)."""
    path = plant_file(tmp_path, "kinds", [REJECTED, ""], "[parameters]\nk_s = 1.7e-3\n[waterway]\n")
    a = run_scenario(path, write=False, fmu_paths=built_fmus).frame
    b = run_scenario(path, write=False, fmu_paths=native_fmus).frame
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        scale = max(1.0, float(np.abs(a[c]).max()))
        assert np.abs(a[c] - b[c]).max() <= 1e-9 * scale, c
    for c in ("Waterway.tank_level", "unit1.PenstockTurbine.flow", "unit2.PenstockTurbine.head"):
        assert np.array_equal(a[c].to_numpy(), b[c].to_numpy()), c


def test_elastic_tunnel_plant_runs_and_the_order_comes_from_the_fmus(tmp_path, native_fmus):
    from hydrocosim.unit.plant import build_plant_execution

    waterway = '[waterway]\ntunnel = "elastic"\nsurge_tank = false\n'
    path = plant_file(tmp_path, "tunnel", [REJECTED, ""], waterway, 1.0)
    scenario = load_scenario(path)
    execution = build_plant_execution(scenario, path, native_fmus)
    # the manifold head answers the outflow at once: the Waterway goes first, then each unit
    assert execution.algorithm.order[:4] == (
        "Waterway",
        "unit1.PenstockTurbine",
        "unit1.Shafting",
        "unit1.GovernorServo",
    )
    out = run_scenario(path, write=False, fmu_paths=native_fmus)
    assert out.complete
    # without a tank the closing unit's flow drop comes back as a wave: B_t dQ at once
    frame = out.frame
    assert frame["Waterway.manifold_head"].iloc[-1] > 1.02
    assert frame["Waterway.tank_level"].iloc[-1] == frame["Waterway.manifold_head"].iloc[-1] * 60


# -- convergence to the monolithic plant ----------------------------------------------------


@pytest.mark.slow
def test_steps_on_a_plant_file_converge_at_each_schemes_order(tmp_path, native_fmus, capsys):
    """``hydrocosim steps`` on the bundled 2-unit plant with one unit rejected (4 s, throttled
    tank): the co-simulation converges to the monolithic plant at order 1 with held inputs and
    2 with extrapolation, for the speeds, heads and the tank level."""
    from hydrocosim import api

    source = (PLANTS / "2-unit" / "reject-one.toml").read_text()
    path = tmp_path / "reject-one.toml"
    path.write_text(
        source.replace("\n[waterway]\n", "\n[parameters]\nk_s = 1.7e-3\n\n[waterway]\n")
    )
    study = api.steps(
        path,
        "5,10,20,40ms",
        rtols=(),  # fixed steps only: their orders
        overrides={"scenario.end_time": 4.0, "fmus.kind": "native"},
        out=tmp_path / "steps",
        plots=False,
    )
    expected = {"jacobi": 1, "gauss-seidel": 1, "jacobi+extrapolation": 2}
    expected["gauss-seidel+extrapolation"] = 2
    for scheme, order in expected.items():
        assert study.orders[scheme] == pytest.approx(order, abs=0.1), scheme
        rows = [r for r in study.rows if r.scheme == scheme]
        tank = [r.tank_level_error_max for r in rows]
        assert all(b > a for a, b in itertools.pairwise(tank)), scheme  # shrinks too
    assert (tmp_path / "steps" / "steps.csv").read_text().count("\n") == 17
    assert max(r.speed_error_max for r in study.rows if r.step == 0.005) < 1e-3


@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_fmi3_plant_is_the_fmi2_plant(tmp_path, built_fmus, built_fmus3, native_fmus, kind):
    """The FMI 3.0 FMUs of a plant (the Waterway's pythonfmu3 shell, the native FMI 3.0 glue)
    give the FMI 2.0 plant's results bit for bit."""
    from hydrocosim.fmus.native import ensure_native_fmus

    fmi3 = built_fmus3 if kind == "pythonfmu" else ensure_native_fmus(fmi_version=3)
    fmi2 = built_fmus if kind == "pythonfmu" else native_fmus
    path = plant_file(tmp_path, "fmi3", [REJECTED, ""], "[parameters]\nk_s = 1.7e-3\n[waterway]\n")
    a = run_scenario(path, write=False, fmu_paths=fmi2).frame
    b = run_scenario(path, write=False, fmu_paths=fmi3).frame
    assert read_model_description(str(fmi3["Waterway"])).fmiVersion == "3.0"
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        assert np.array_equal(a[c].to_numpy(), b[c].to_numpy()), c
