"""The surface-cluster turbine's coefficients as catalogue parameters and parameter set files:
the paper's values are the defaults (source paper Eq. 2); a set file beside a scenario (or given
with ``--parameter-set``) describes another runner for the scenario reader, the co-simulation
and the monolithic reference alike; a malformed set file, and coefficients that make the
turbine singular or unsteady, are refused in one line naming the file and the parameter."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
from native_support import OTHER_RUNNER

from hydrocosim import cli
from hydrocosim.errors import EXIT_BAD_INPUT, ScenarioError
from hydrocosim.fmus.physics import turbine
from hydrocosim.fmus.physics.parameters import (
    ParameterError,
    catalogue,
    parameter_values,
    read_parameter_set_file,
)
from hydrocosim.fmus.physics.turbine import SurfaceCluster
from hydrocosim.unit.monolithic import coupled_system, monolithic_frame
from hydrocosim.unit.runner import default_out_dir, run_scenario
from hydrocosim.unit.scenario import load_scenario

CLOSURE = """[scenario]
case = "1.3"
formulation = "per-unit"
parameter_set = "{set}"
end_time = 3.0
stop_at_standstill = true

[coupling]
step = 0.01

[governor]
mode = "law"
law = [[0.0, 1.0], [4.0, 0.5], [20.0, 0.0]]
"""


def write_set(path: Path, runner: SurfaceCluster, base: str = "fit5") -> Path:
    lines = [f'description = "another runner"\nbase = "{base}"']
    lines += [f"{name} = {value!r}" for name, value in runner.as_dict().items()]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def case(tmp_path):
    """A closure scenario in runners/ with the other runner's set file beside it."""
    folder = tmp_path / "runners"
    folder.mkdir()
    write_set(folder / "other.toml", OTHER_RUNNER)
    path = folder / "case-1.3.toml"
    path.write_text(CLOSURE.format(set="other.toml"))
    return path


def test_the_defaults_are_the_papers_coefficients():
    paper = {
        "e_x1": -0.16,
        "e_x0": -0.3,
        "e_h1": 1.67,
        "c_y1": 1.548,
        "c_y2": 1.2,
        "c_y3": 0.385,
        "c_yx": 0.6,
        "y_b1": 0.6,
        "y_b2": 0.85,
        "e_qx": -0.15,
        "e_qy0": 1.65,
        "e_qy1": -1.0,
        "e_qh0": 0.17,
        "e_qh1": 0.4,
    }  # Eq. 2 as printed
    assert SurfaceCluster.paper().as_dict() == paper
    cat = catalogue()
    for name in turbine.PARAMETER_NAMES:
        p = cat[name]
        assert (p.block, p.source, p.unit) == ("PenstockTurbine", "paper Eq. 2", "1")
        assert "Eq. 2" in p.description and p.check(p.value) is None
    assert SurfaceCluster.paper().problem("per-unit") is None


def test_a_set_file_beside_the_scenario_describes_another_runner(case):
    scenario = load_scenario(case)
    assert Path(scenario.scenario.parameter_set) == (case.parent / "other.toml").absolute()
    assert scenario.runner() == OTHER_RUNNER
    assert scenario.model_values()["T_w"] == 2.0  # the base set fit5 under the file
    # the results go where the scenario's go, whatever its set: the set is in results.json
    assert default_out_dir(scenario, case) == Path("results") / "case-1.3"
    assert coupled_system(scenario, case).runner == OTHER_RUNNER
    # a [parameters] override goes on top of the file
    changed = load_scenario(case, {"parameters.c_y3": 0.6})
    assert changed.runner() == dataclasses.replace(OTHER_RUNNER, c_y3=0.6)
    file = read_parameter_set_file(case.parent / "other.toml")
    assert (file.base, file.description, file.values) == ("fit5", "another runner", {
        **OTHER_RUNNER.as_dict()})  # fmt: skip


def test_the_monolithic_reference_and_the_cosimulation_take_the_set(case, native_fmus):
    """Both solve the other runner's unit: the co-simulation converges to the monolithic
    reference at first order in the step (Jacobi, held inputs), and that is not the paper's
    runner's transient."""
    errors = {}
    for step in (0.01, 0.005):
        scenario = load_scenario(case, {"coupling.step": step})
        mono = monolithic_frame(scenario, case)
        out = run_scenario(case, {"fmus.kind": "native", "coupling.step": step}, write=False)
        assert out.result.complete, out.result.message
        speed = out.result.frame["Shafting.speed"].to_numpy()
        errors[step] = np.abs(speed - mono["Shafting.speed"].to_numpy()).max()
    assert errors[0.005] < 5e-4 and 1.8 < errors[0.01] / errors[0.005] < 2.2, errors
    paper = monolithic_frame(load_scenario(case, {"scenario.parameter_set": "fit5"}), case)
    assert np.abs(paper["Shafting.speed"] - mono["Shafting.speed"]).max() > 1e-2


BAD_FILES = {
    "unknown parameter": ("e_xx = 1.0\n", "e_xx: unknown parameter"),
    "text value": ('e_x1 = "steep"\n', "e_x1: expected a number"),
    "out of range": ("c_y1 = -1.0\n", "c_y1: expected a number in (0, 10]"),
    "unknown base": ('base = "table9"\n', "base: expected one of table1"),
    "not TOML": ("e_x1 = \n", "not valid TOML"),
}


@pytest.mark.parametrize("name", list(BAD_FILES))
def test_a_malformed_set_file_is_one_line_naming_the_file_and_key(tmp_path, name, capsys):
    text, expected = BAD_FILES[name]
    (tmp_path / "bad.toml").write_text(text)
    scenario = tmp_path / "case.toml"
    scenario.write_text(CLOSURE.format(set="bad.toml"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(scenario)
    message = str(info.value)
    assert message.startswith(f"{scenario}: scenario.parameter_set: parameter set file ")
    assert str(tmp_path / "bad.toml") in message and expected in message
    assert "\n" not in message
    with pytest.raises(ParameterError, match=re.escape(expected)):
        parameter_values(str(tmp_path / "bad.toml"))
    assert cli.main(["run", str(scenario), "--no-progress"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and expected in err


def test_a_missing_set_file_and_an_unknown_set_name(tmp_path):
    scenario = tmp_path / "case.toml"
    scenario.write_text(CLOSURE.format(set="gone.toml"))
    with pytest.raises(ScenarioError, match=r"gone\.toml: file does not exist"):
        load_scenario(scenario)
    scenario.write_text(CLOSURE.format(set="table9"))
    with pytest.raises(ScenarioError, match=r"or a parameter set file \(\*\.toml\)"):
        load_scenario(scenario)


REFUSED = [
    # (where the bad value is, change, the parameter named, the field blamed)
    ("file", {"y_b1": 0.9}, "y_b2", "scenario.parameter_set"),
    ("override", {"y_b2": 0.3}, "y_b2", "parameters.y_b2"),
    ("override", {"e_qh1": -0.25}, "e_qh1", "parameters.e_qh1"),
    ("override", {"e_qx": -0.2}, "e_qy0", "parameters.e_qx"),
    ("file", {"e_qy0": 1.5}, "e_qy0", "scenario.parameter_set"),
]


@pytest.mark.parametrize(("where", "change", "parameter", "field"), REFUSED)
def test_the_reader_refuses_a_singular_or_unsteady_runner(
    tmp_path, capsys, where, change, parameter, field
):
    runner = dataclasses.replace(OTHER_RUNNER, **change) if where == "file" else OTHER_RUNNER
    write_set(tmp_path / "runner.toml", runner)
    scenario = tmp_path / "case.toml"
    scenario.write_text(CLOSURE.format(set="runner.toml"))
    overrides = {f"parameters.{k}": v for k, v in change.items()} if where == "override" else {}
    with pytest.raises(ScenarioError) as info:
        load_scenario(scenario, overrides)
    assert info.value.field == field
    assert f"{parameter}: expected" in str(info.value)
    if where == "override":  # the command line is blamed for its --set
        args = [item for k, v in change.items() for item in ("--set", f"{k}={v}")]
        code = cli.main(["run", str(scenario), "--no-progress", *args])
        assert code == EXIT_BAD_INPUT
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--set {next(iter(change))}: {parameter}: expected" in err


def test_the_deviation_formulation_needs_no_steady_per_unit_rated_point(tmp_path):
    """q_s(0, 0) = 0 whatever the coefficients: the deviation model's rated point is steady."""
    runner = dataclasses.replace(OTHER_RUNNER, e_qy0=1.6)
    assert runner.problem("deviation") is None and runner.problem("per-unit") is not None
    write_set(tmp_path / "runner.toml", runner, base="table1")
    scenario = tmp_path / "case.toml"
    text = CLOSURE.format(set="runner.toml").replace('"per-unit"', '"deviation"')
    scenario.write_text(text.replace('mode = "law"', 'mode = "pid"').split("law = ")[0])
    assert load_scenario(scenario).runner() == runner


def test_the_deviation_summary_warns_at_the_runners_own_limits():
    import pandas as pd

    from hydrocosim.unit.summary import deviation_validity

    frame = pd.DataFrame({"time": [0.0, 1.0, 2.0], "GovernorServo.opening": [0.0, -0.3, -0.6]})
    other = deviation_validity(frame, OTHER_RUNNER)
    assert [w.split(" at t")[0].rsplit(" ", 1)[1] for w in other[:2]] == ["0.8", "0.5"]
    assert "e_qh = 0.2 + 0.35 y falls to -0.0100" in other[2] and "(y = -0.5714)" in other[2]
    assert "(c = 1.7)" in other[0]
    paper = deviation_validity(frame, SurfaceCluster.paper())
    assert "limit 0.85" in paper[0] and "limit 0.6" in paper[1] and "(y = -0.425)" in paper[2]


def test_an_fmu_without_the_runners_coefficients_runs_only_the_papers_runner(case, built_fmus):
    """A PenstockTurbine FMU built before the coefficients were parameters (here: the built one
    with them taken out of its interface) takes the paper's runner and nothing else."""
    from dataclasses import replace

    from hydrocosim.cosim.model import read_model_info
    from hydrocosim.errors import ModelError
    from hydrocosim.unit.runner import block_parameters

    models = {b: read_model_info(built_fmus[b]) for b in ("GovernorServo", "Shafting")}
    full = read_model_info(built_fmus["PenstockTurbine"])
    old = {n: v for n, v in full.variables.items() if n not in turbine.PARAMETER_NAMES}
    models["PenstockTurbine"] = replace(full, variables=old)
    paper = load_scenario(case, {"scenario.parameter_set": "fit5"})
    params = block_parameters(paper, models, case)["PenstockTurbine"]
    assert params["T_w"] == 2.0 and not set(turbine.PARAMETER_NAMES) & set(params)
    with pytest.raises(ModelError, match=r"lacks catalogue parameters e_x1, e_x0, e_h1"):
        block_parameters(load_scenario(case), models, case)
    models["PenstockTurbine"] = full
    assert block_parameters(load_scenario(case), models, case)["PenstockTurbine"]["c_y1"] == 1.7


def test_a_set_file_keyword_is_relative_to_the_current_folder(case, monkeypatch):
    from hydrocosim.api import dotted_overrides

    monkeypatch.chdir(case.parent)
    overrides = dotted_overrides({"parameter_set": "other.toml"})
    assert overrides["scenario.parameter_set"] == str(case.parent / "other.toml")
    assert load_scenario(case, overrides).runner() == OTHER_RUNNER
    assert dotted_overrides({"parameter_set": "fit5"})["scenario.parameter_set"] == "fit5"
