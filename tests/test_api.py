"""The Python API: hydrocosim.run/suite/steps/export/build over files and in-code scenarios."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import pytest

import hydrocosim
from hydrocosim import Scenario, ScenarioError
from hydrocosim.unit.summary import RECORD_KEYS

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def test_run_a_scenario_built_in_code_writes_nothing(built_fmus, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    law = [(0.0, 1.0), (4.0, 0.7), (20.0, 0.0)]
    scenario = Scenario.closure_law(law, case="my-law", end_time=2.0)
    out = hydrocosim.run(scenario, fmu_paths=built_fmus)
    assert out.complete and out.error is None
    assert out.frame.columns[0] == "time" and "Shafting.speed" in out.frame.columns
    assert out.frame["time"].iloc[-1] == pytest.approx(2.0)
    assert list(out.record)[: len(RECORD_KEYS)] == list(RECORD_KEYS)
    assert out.summary["parameter_set"] == "fit5" and out.summary["closing_time"] == 20.0
    assert out.out_dir is None and not out.files
    assert list(tmp_path.iterdir()) == []  # nothing written unless asked


def test_keyword_overrides_reach_the_scenario(built_fmus):
    scenario = Scenario.load_step(-0.05, end_time=1.0, time=0.5)
    out = hydrocosim.run(scenario, step=0.02, T_w=1.0, fmu_paths=built_fmus, end_time=0.4)
    assert out.summary["step"] == 0.02 and out.summary["end_time"] == 0.4
    assert out.scenario.parameters == {"T_w": 1.0}
    assert out.scenario.scenario.case == "load-5"


def test_model_parameters_as_a_mapping_are_checked_before_anything_runs(tmp_path, built_fmus):
    """``parameters={...}`` sets ``[parameters]`` beside the keywords for scenario fields; an
    unknown name, a scenario field, a name given twice or a value out of the catalogue's range
    is a one-line error naming ``parameters`` before any FMU is built or a folder written."""
    scenario = Scenario.load_step(-0.05, end_time=1.0, time=0.5)
    out = hydrocosim.run(
        scenario, parameters={"T_w": 1.0, "k_p": 2.5}, end_time=0.2, fmu_paths=built_fmus
    )
    assert out.scenario.parameters == {"T_w": 1.0, "k_p": 2.5}
    assert out.summary["end_time"] == 0.2
    bad = [
        ({"T_ww": 1.0}, {}, r"^parameters: T_ww: expected a model parameter .*did you mean T_w"),
        ({"step": 0.01}, {}, r"^parameters: step: .*scenario fields are keyword arguments"),
        ({"T_w": 1.0}, {"T_w": 2.0}, r"^parameters: T_w: given twice"),
        ({"T_w": -1.0}, {}, r"^parameters: T_w: expected a number in \(0, 100\] s, got -1"),
    ]
    for parameters, keywords, message in bad:
        with pytest.raises(ScenarioError, match=message):
            hydrocosim.run(scenario, out=tmp_path / "o", parameters=parameters, **keywords)
        assert not (tmp_path / "o").exists()


def test_an_unknown_keyword_is_a_one_line_error():
    with pytest.raises(ScenarioError, match=r"keyword argument: stpe: expected one of step"):
        hydrocosim.run(SCENARIOS / "load" / "steady.toml", stpe=0.005)


def test_run_a_file_into_a_folder(built_fmus, tmp_path):
    out = hydrocosim.run(
        SCENARIOS / "load" / "steady.toml",
        out=tmp_path / "o",
        end_time=0.5,
        plots=False,
        fmu_paths=built_fmus,
    )
    assert out.out_dir == tmp_path / "o"
    assert {"csv", "parquet", "summary"} <= set(out.files)
    assert all(p.is_file() for p in out.files.values())


def test_suite_of_files_without_out_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    files = [SCENARIOS / "load" / "steady.toml", SCENARIOS / "closure" / "fit5" / "case-1.1.toml"]
    result = hydrocosim.suite(files, end_time=0.5, plots=False)
    assert [s["complete"] for s in result.summaries] == [True, True]
    assert len(result.records) == 2 and result.exit_code == 0
    assert list(result.closure["case"]) == ["1.1"] and list(result.load["case"]) == ["steady"]
    assert list(tmp_path.iterdir()) == []


def test_export_of_an_in_code_scenario(built_fmus, tmp_path):
    scenario = Scenario.load_step(-0.05, end_time=1.0, time=0.5)
    path = hydrocosim.export(scenario, tmp_path / "s.ssp", fmu_paths=built_fmus)
    assert path.is_file() and path.stat().st_size > 0


def test_only_the_hydrocosim_package_is_installed_at_the_top_level():
    dist = importlib.metadata.distribution("hydrocosim")
    assert (dist.read_text("top_level.txt") or "").split() == ["hydrocosim"]
    if str(getattr(dist, "_path", "")).endswith(".dist-info"):  # not a source tree's egg-info
        installed = [str(f) for f in dist.files or [] if str(f).endswith(".py")]
        # a wheel install lists its modules: all under hydrocosim/ (an editable one, its hook)
        assert installed and all(
            f.startswith(("hydrocosim/", "__editable__")) for f in installed
        ), installed
    assert hydrocosim.__version__ == importlib.metadata.version("hydrocosim")


def test_the_version_is_the_changelogs_next_or_last_release():
    """Between releases a development version of the release CHANGELOG.md's *Unreleased*
    section names; at a release that version, its section dated."""
    import re

    from hydrocosim import results

    changelog = (Path(__file__).parents[1] / "CHANGELOG.md").read_text()
    top = re.search(r"^## \[([^\]]+)\] - (\S+)$", changelog, re.M)
    assert top, "CHANGELOG.md has no version section"
    version = hydrocosim.__version__
    if top.group(1) == "Unreleased":
        assert re.fullmatch(re.escape(top.group(2)) + r"\.dev\d+", version), version
    else:
        assert re.fullmatch(r"\d+\.\d+\.\d+", version) and version == top.group(1), version
    assert results._source_version() == f"{hydrocosim.__version__}+source"
