"""Where results go: one rule for ``run`` and ``suite`` (the scenario's path below the nearest
folder named ``scenarios``), overrides recorded in the folder's metadata, and a folder owned by
the scenario's full identity (that path and the digest of its content), never by the file's
name and case."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from reliability_support import CLOSURE, LOAD_STEP

from hydrocosim import api, cli
from hydrocosim.unit.result_paths import default_out_dir, scenario_digest, scenario_name
from hydrocosim.unit.scenario import load_scenario
from hydrocosim.unit.suite import case_out_dirs, collect

SHORT = CLOSURE  # 10 steps


@pytest.fixture(autouse=True)
def _fmus(built_fmus, monkeypatch):
    paths = built_fmus
    import hydrocosim.fmus.build

    monkeypatch.setattr(hydrocosim.fmus.build, "ensure_fmus", lambda *a, **k: dict(paths))


def _tree(tmp_path: Path) -> Path:
    """scenarios/closure/fit5/case-1.1.toml and scenarios/closure/table1/case-1.1.toml (two
    files of one name and case, different content) and scenarios/load/d5.toml."""
    root = tmp_path / "project" / "scenarios"
    for folder, text in (
        ("closure/fit5", SHORT),
        ("closure/table1", SHORT.replace('"fit5"', '"table1"')),
    ):
        (root / folder).mkdir(parents=True)
        (root / folder / "case-1.1.toml").write_text(text)
    (root / "load").mkdir()
    (root / "load" / "d5.toml").write_text(LOAD_STEP.replace("end_time = 0.5", "end_time = 0.1"))
    return root


def test_run_and_suite_put_a_scenario_in_one_place(tmp_path, monkeypatch):
    root = _tree(tmp_path)
    monkeypatch.chdir(tmp_path / "project")
    case = root / "closure" / "fit5" / "case-1.1.toml"
    expected = Path("results") / "closure" / "fit5" / "case-1.1"
    assert default_out_dir(load_scenario(case), case) == expected
    # the suite of any folder of the tree: the same folder under the results root
    for given in (root, root / "closure", root / "closure" / "fit5", case):
        paths, mirrored = collect(given)
        assert case in paths
        assert case_out_dirs([case], Path("results"), mirrored) == [expected]
    # a file outside any scenarios folder: below the folder given to suite, else its name
    mine = tmp_path / "mine" / "a" / "x.toml"
    mine.parent.mkdir(parents=True)
    mine.write_text(SHORT)
    assert scenario_name(mine, tmp_path / "mine") == "a/x.toml"
    assert scenario_name(mine) == "x.toml"
    assert default_out_dir(load_scenario(mine), mine) == Path("results") / "x"
    assert cli.main(["run", str(case), "--no-plots", "--no-progress"]) == 0
    assert cli.main(["suite", str(root / "closure" / "fit5"), "--no-plots", "--no-progress"]) == 0
    summary = json.loads((expected / "summary.json").read_text())
    assert summary["scenario"] == "closure/fit5/case-1.1.toml"
    assert sorted(p.name for p in Path("results").iterdir()) == ["closure", "suite"]


def test_overrides_are_recorded_where_the_results_are(tmp_path, monkeypatch):
    root = _tree(tmp_path)
    monkeypatch.chdir(tmp_path / "project")
    case = root / "closure" / "fit5" / "case-1.1.toml"
    argv = ["run", str(case), "--set", "T_w=1.9", "--step", "0.005", "--no-plots"]
    assert cli.main([*argv, "--no-progress"]) == 0
    meta = json.loads(Path("results/closure/fit5/case-1.1/results.json").read_text())
    assert meta["overrides"] == {
        "coupling.step": {"value": 0.005, "from": "command line --step"},
        "parameters.T_w": {"value": 1.9, "from": "command line --set T_w"},
    }
    assert meta["result_set"] == {
        "scenario": "closure/fit5/case-1.1.toml",
        "case": "1.1",
        "sha256": scenario_digest(case),
    }
    # an override does not make it another scenario: the same folder, replaced
    assert cli.main(["run", str(case), "--no-plots", "--no-progress"]) == 0
    meta = json.loads(Path("results/closure/fit5/case-1.1/results.json").read_text())
    assert meta["overrides"] == {}


def test_a_file_of_the_same_name_and_case_elsewhere_is_another_scenario(tmp_path, capsys):
    root = _tree(tmp_path)
    out = tmp_path / "res"
    fit5, table1 = root / "closure" / "fit5", root / "closure" / "table1"
    # each suite alone, into one --out: the old rule put both in res/case-1.1
    assert api.suite(fit5, out=out, plots=False).exit_code == 0
    assert api.suite(table1, out=out, plots=False).exit_code == 0
    for folder, parameter_set in (("fit5", "fit5"), ("table1", "table1")):
        s = json.loads((out / "closure" / folder / "case-1.1" / "summary.json").read_text())
        assert s["parameter_set"] == parameter_set
    # one file's results put into the other's folder by --out: refused, naming both
    target = out / "closure" / "fit5" / "case-1.1"
    argv = ["run", str(table1 / "case-1.1.toml"), "--out", str(target), "--no-plots"]
    assert cli.main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "holds the results of another scenario (case '1.1' from closure/fit5/case-1.1" in err
    assert "not of case '1.1' from closure/table1/case-1.1.toml" in err and "--force" in err


def test_an_edited_scenario_needs_force_to_replace_its_results(tmp_path, capsys):
    root = _tree(tmp_path)
    case = root / "closure" / "fit5" / "case-1.1.toml"
    out = tmp_path / "res"
    argv = ["run", str(case), "--out", str(out), "--no-plots", "--no-progress"]
    assert cli.main(argv) == 0
    case.write_text(SHORT.replace("[4.0, 0.7]", "[4.0, 0.6]"))
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "holds the results of an earlier content of closure/fit5/case-1.1.toml" in err
    assert "use --force" in err
    assert cli.main([*argv, "--force"]) == 0
    meta = json.loads((out / "results.json").read_text())
    assert meta["result_set"]["sha256"] == scenario_digest(case)


def test_the_api_names_its_keywords_and_the_command_line_its_options(tmp_path, capsys):
    import inspect

    import hydrocosim

    for function in (hydrocosim.run, hydrocosim.steps, hydrocosim.export, hydrocosim.suite):
        assert "out_option" not in inspect.signature(function).parameters
    root = _tree(tmp_path)
    fit5, table1 = root / "closure" / "fit5" / "case-1.1.toml", root / "closure" / "table1"
    out = tmp_path / "res"
    assert cli.main(["run", str(fit5), "--out", str(out), "--no-plots", "--no-progress"]) == 0
    with pytest.raises(hydrocosim.ScenarioError) as exc:
        hydrocosim.run(table1 / "case-1.1.toml", out=out, plots=False)
    assert exc.value.field == "out" and "use force=True to replace them" in str(exc.value)
    argv = ["run", str(table1 / "case-1.1.toml"), "--out", str(out), "--no-plots", "--no-progress"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert f"{out}: --out: holds the results of another scenario" in err and "--force" in err
