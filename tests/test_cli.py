"""The ``hydrocosim`` command line, called in process."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from hydrocosim import cli
from hydrocosim.results import read_parquet
from hydrocosim.unit.summary import RECORD_KEYS

ROOT = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(autouse=True)
def _fmus(built_fmus, monkeypatch):
    paths = built_fmus
    import hydrocosim.fmus.build

    monkeypatch.setattr(hydrocosim.fmus.build, "ensure_fmus", lambda *a, **k: dict(paths))


def test_run_writes_results_summary_plots_and_json(tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(
        [
            "run",
            str(ROOT / "closure" / "fit5" / "case-1.1.toml"),
            "--end",
            "1",
            "--step",
            "0.005",
            "--scheme",
            "gauss-seidel",
            "--set",
            "T_w=2.5",
            "--out",
            str(out),
            "--json",
            str(tmp_path / "r.json"),
            "--no-progress",
        ]
    )
    assert code == 0
    stdout = capsys.readouterr().out
    assert f"results written to {out}" in stdout and "max speed" in stdout
    assert {p.name for p in out.iterdir()} >= {
        "results.csv",
        "results.parquet",
        "summary.json",
        "timeseries.png",
        "displacements.png",
    }
    records = json.loads((tmp_path / "r.json").read_text())
    assert isinstance(records, list) and len(records) == 1
    rec = records[0]
    assert list(rec)[: len(RECORD_KEYS)] == list(RECORD_KEYS)
    assert rec["case"] == "1.1" and rec["parameter_set"] == "fit5" and rec["complete"] is True
    assert rec["settled_amplitude"] is None
    assert rec["guarantee_pass"] is None  # the run ended before T_close = 20 s
    frame, meta = read_parquet(out / "results.parquet")
    assert frame["time"].iloc[-1] == 1.0 and len(frame) == 201
    sc = meta["scenario"]
    assert sc["coupling"]["step"] == 0.005 and sc["coupling"]["scheme"] == "gauss-seidel"
    assert sc["parameters"] == {"T_w": 2.5}


def test_run_default_out_dir(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = cli.main(
        ["run", str(ROOT / "load" / "steady.toml"), "--end", "0.2", "--no-plots", "--no-progress"]
    )
    assert code == 0
    assert (tmp_path / "results" / "load" / "steady" / "summary.json").is_file()


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "nope.toml"],
        ["run", "SCEN", "--set", "T_w"],
        ["run", "SCEN", "--set", "T_w=fast"],
        ["run", "SCEN", "--set", "nonsense=1"],
        ["run", "SCEN", "--step", "-0.01"],
        ["run", "SCEN", "--end", "0.005", "--step", "0.01"],
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_traceback(argv, capsys):
    argv = [a.replace("SCEN", str(ROOT / "load" / "steady.toml")) for a in argv]
    assert cli.main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hydrocosim: error: ") and err.count("\n") == 1
    assert "Traceback" not in err


def test_bad_scenario_file_names_file_and_field(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        (ROOT / "load" / "steady.toml")
        .read_text()
        .replace('scheme = "gauss-seidel"', 'scheme = "jacobbi"')
    )
    assert cli.main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: coupling.scheme: " in err and "'jacobbi'" in err


def test_debug_shows_the_traceback(capsys):
    assert cli.main(["run", "nope.toml", "--debug"]) == 2
    assert "Traceback" in capsys.readouterr().err


def test_run_failure_exits_1_and_writes_partial_results(tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(
        [
            "run",
            str(ROOT / "load" / "steady.toml"),
            "--end",
            "2",
            "--out",
            str(out),
            "--json",
            str(tmp_path / "r.json"),
            "--no-progress",
            "--no-plots",
        ]
    )
    assert code == 0
    bad = tmp_path / "absurd.toml"
    bad.write_text(
        (ROOT / "load" / "steady.toml").read_text().replace("initial = 0.0", "initial = -100.0")
    )
    args = ["run", str(bad), "--out", str(out), "--json", str(tmp_path / "r.json"), "--no-progress"]
    assert cli.main(args) == 2  # the folder holds another scenario's results (steady.toml)
    assert "use --force" in capsys.readouterr().err
    code = cli.main([*args, "--force"])
    assert code == 1
    assert "INCOMPLETE" in capsys.readouterr().out
    rec = json.loads((tmp_path / "r.json").read_text())[0]
    # the absurd load drives the turbine's head equation or the shaft out of range first
    assert rec["complete"] is False
    assert "Shafting" in rec["error"] or "PenstockTurbine" in rec["error"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    frame, meta = read_parquet(out / "results.parquet")
    assert meta["complete"] is False and len(frame) >= 1
    # the complete set it replaced is kept beside it
    previous = json.loads((tmp_path / "out.previous" / "summary.json").read_text())
    assert previous["complete"] is True and previous["scenario"] == "load/steady.toml"


@pytest.mark.slow  # two worker processes: 19.5 s on a loaded machine
def test_suite_runs_a_folder_in_parallel(tmp_path, capsys):
    folder = tmp_path / "scen"
    (folder / "sub").mkdir(parents=True)
    shutil.copy(ROOT / "closure" / "fit5" / "case-1.2.toml", folder / "case-1.2.toml")
    shutil.copy(ROOT / "load" / "decrease-5.toml", folder / "sub" / "decrease-5.toml")
    out = tmp_path / "res"
    code = cli.main(
        [
            "suite",
            str(folder),
            "--end",
            "1",
            "--jobs",
            "2",
            "--out",
            str(out),
            "--json",
            str(tmp_path / "s.json"),
            "--no-progress",
        ]
    )
    assert code == 0
    stdout = capsys.readouterr().out
    assert "Closure laws" in stdout and "1.2" in stdout and "load-5" in stdout
    records = json.loads((tmp_path / "s.json").read_text())
    assert [r["case"] for r in records] == ["1.2", "load-5"]
    assert all(list(r)[: len(RECORD_KEYS)] == list(RECORD_KEYS) for r in records)
    # the results tree mirrors the scenario tree
    assert (out / "case-1.2" / "results.parquet").is_file()
    assert (out / "sub" / "decrease-5" / "results.csv").is_file()
    assert (out / "suite" / "comparison.png").is_file()
    assert (out / "suite" / "closure.csv").is_file()


def test_suite_with_a_bad_file_runs_the_others_and_exits_2(tmp_path, capsys):
    folder = tmp_path / "scen"
    folder.mkdir()
    shutil.copy(ROOT / "load" / "steady.toml", folder / "steady.toml")
    (folder / "broken.toml").write_text("[scenario]\ncase = 'x'\n")
    code = cli.main(
        [
            "suite",
            str(folder),
            "--end",
            "0.1",
            "--out",
            str(tmp_path / "res"),
            "--json",
            str(tmp_path / "s.json"),
            "--no-progress",
            "--no-plots",
        ]
    )
    assert code == 2
    records = {r["case"]: r for r in json.loads((tmp_path / "s.json").read_text())}
    assert records["steady"]["complete"] is True
    assert records["broken"]["complete"] is False
    assert "scenario.formulation" in records["broken"]["error"]


def test_empty_suite_folder_is_bad_input(tmp_path, capsys):
    assert cli.main(["suite", str(tmp_path)]) == 2


def test_build_prints_the_folder(tmp_path, monkeypatch, capsys):
    import hydrocosim.fmus.build

    def fake_build(out_dir=None, fmi_version=2):
        return {
            b: Path(out_dir) / f"{b}.fmu" for b in ("PenstockTurbine", "GovernorServo", "Shafting")
        }

    monkeypatch.setattr(hydrocosim.fmus.build, "build_fmus", fake_build)
    assert cli.main(["build", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path)
