"""No long phase runs silently: building FMUs, the monolithic reference of ``steps`` and writing
the plots are announced as they start (hydrocosim.phases), and the command line shows each as
one line on stderr (and nothing with --no-progress)."""

from __future__ import annotations

import functools
from pathlib import Path

from orchestrator_mocks import MOCK_PATHS, mock_factory
from reliability_support import CLOSURE, LOAD_STEP, write

from hydrocosim import api, cli
from hydrocosim.phases import announce, listening
from hydrocosim.unit.describe import phase_text
from hydrocosim.unit.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]


def _recorder():
    events: list[tuple[str, dict]] = []
    return events, lambda phase, detail: events.append((phase, detail))


def test_a_build_of_the_fmus_is_announced_before_it_starts(tmp_path, monkeypatch):
    import hydrocosim.fmus.build as build
    from hydrocosim.unit.fmu_sets import built_fmus

    monkeypatch.setenv("HYDROCOSIM_FMU_DIR", str(tmp_path / "cache"))
    events, record = _recorder()
    monkeypatch.setattr(
        build, "build_fmus", lambda out, fmi: (record("built", {}), {"Shafting": Path(out)})[1]
    )
    with listening(record):
        built_fmus("pythonfmu", 2)
    assert [e[0] for e in events] == ["build", "built"]  # announced, then built
    detail = events[0][1]
    assert detail["kind"] == "pythonfmu" and detail["fmi"] == 2
    assert detail["folder"] == build.default_fmu_dir(2)
    text = phase_text("build", detail)
    assert text.startswith("building the pythonfmu FMUs (FMI 2) from the sources into ")
    assert "about 15 s" in text


def test_the_reference_of_steps_and_the_plots_of_a_run_are_announced(tmp_path):
    events, record = _recorder()
    path = write(tmp_path, LOAD_STEP.replace("end_time = 0.5", "end_time = 0.2"))
    with listening(record):
        study = api.steps(path, "10,20ms", schemes=["jacobi"])
    # the reference first (the session's first run builds the FMUs after it)
    assert study.rows and [e[0] for e in events if e[0] != "build"] == ["reference"]
    assert events[0] == ("reference", {"end_time": 0.2})
    assert "monolithic reference" in phase_text(*events[0])
    events.clear()
    with listening(record):
        out = run_scenario(
            write(tmp_path, CLOSURE, "c.toml"),
            None,
            tmp_path / "out",
            fmu_paths=MOCK_PATHS,
            factory=mock_factory(),
        )
    assert events == [("plots", {"folder": events[0][1]["folder"], "plots": True})]
    assert out.complete and phase_text(*events[0]) == "writing the plots and report.html"
    announce("plots", plots=False)  # nobody listens: nothing happens


def test_the_command_line_shows_each_phase_as_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(
        api,
        "run_scenario",
        functools.partial(run_scenario, fmu_paths=MOCK_PATHS, factory=mock_factory()),
    )
    path = write(tmp_path, CLOSURE, "c.toml")
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().err
    assert "hydrocosim: writing the plots and report.html\n" in err
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    assert "writing the plots" not in capsys.readouterr().err
