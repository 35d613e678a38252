"""A suite never writes two
scenarios into one folder; its results tree mirrors the scenario tree."""

from __future__ import annotations

import json

import pytest
from reliability_support import CLOSURE, LOAD_STEP

from hydrocosim import api, cli
from hydrocosim.errors import ScenarioError


@pytest.fixture(autouse=True)
def _fmus(built_fmus, monkeypatch):
    paths = built_fmus
    import hydrocosim.fmus.build

    monkeypatch.setattr(hydrocosim.fmus.build, "ensure_fmus", lambda *a, **k: dict(paths))


def _tree(tmp_path):
    folder = tmp_path / "scen"
    for sub, text in (("a", CLOSURE), ("b", LOAD_STEP)):
        (folder / sub).mkdir(parents=True)
        (folder / sub / "x.toml").write_text(text.replace("end_time = 0.5", "end_time = 0.1"))
    return folder


def test_two_files_of_one_name_get_two_folders(tmp_path):
    folder = _tree(tmp_path)
    out = tmp_path / "res"
    result = api.suite(folder, out=out, plots=False)
    assert result.exit_code == 0, [s.get("error") for s in result.summaries]
    a = json.loads((out / "a" / "x" / "summary.json").read_text())
    b = json.loads((out / "b" / "x" / "summary.json").read_text())
    assert (a["case"], b["case"]) == ("1.1", "load-5")
    assert (a["scenario"], b["scenario"]) == ("a/x.toml", "b/x.toml")
    assert [r["scenario"] for r in result.records] == ["a/x.toml", "b/x.toml"]
    # the second run does not replace the first: both folders hold their own results
    assert json.loads((out / "a" / "x" / "results.json").read_text())["scenario_file"] == "a/x.toml"
    # running the suite again replaces each folder with its own scenario's results
    assert api.suite(folder, out=out, plots=False).exit_code == 0


def test_a_folder_of_the_suite_that_would_be_shared_is_refused(tmp_path):
    from hydrocosim.unit.suite import case_out_dirs

    folder = _tree(tmp_path)
    path = folder / "a" / "x.toml"
    with pytest.raises(ScenarioError, match="its results would go to"):
        case_out_dirs([path, path], tmp_path / "res", folder)
    with pytest.raises(ScenarioError, match="holds the suite tables"):
        (folder / "suite").mkdir()
        case_out_dirs([folder / "suite" / "y.toml"], tmp_path / "res", folder)


def test_a_suite_does_not_overwrite_another_scenarios_folder(tmp_path):
    folder = _tree(tmp_path)
    out = tmp_path / "res"
    assert api.suite(folder, out=out, plots=False).exit_code == 0
    (folder / "a" / "x.toml").write_text(CLOSURE.replace('case = "1.1"', 'case = "other"'))
    before = (out / "a" / "x" / "summary.json").read_bytes()
    with pytest.raises(ScenarioError, match="holds the results of another scenario"):
        api.suite(folder, out=out, plots=False)  # before the first run
    assert (out / "a" / "x" / "summary.json").read_bytes() == before
    assert api.suite(folder, out=out, plots=False, force=True).exit_code == 0


def test_the_suite_names_a_bad_file_once(tmp_path, capsys):
    folder = tmp_path / "scen"
    folder.mkdir()
    (folder / "broken.toml").write_text("[scenario]\ncase = 'x'\n")
    (folder / "ok.toml").write_text(CLOSURE)
    code = cli.main(
        ["suite", str(folder), "--out", str(tmp_path / "res"), "--no-progress", "--no-plots"]
    )
    assert code == 2
    lines = [line for line in capsys.readouterr().out.splitlines() if "broken.toml" in line]
    assert len(lines) == 1 and lines[0].count("broken.toml") == 1, lines
    assert "scenario.formulation: required field is missing" in lines[0]
