"""No long phase runs silently: building FMUs, the monolithic reference of ``steps`` and writing
the plots and report are phases (hydrocosim.phases) whose start and end reach the listener, and
the command line shows each as a line on stderr (nothing with --no-progress)."""

from __future__ import annotations

import functools
from pathlib import Path

from orchestrator_mocks import MOCK_PATHS, mock_factory
from reliability_support import CLOSURE, LOAD_STEP, write

from hydrocosim import api, cli, phases
from hydrocosim.unit.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]


def test_a_build_of_the_fmus_is_announced_before_it_starts(tmp_path, monkeypatch):
    import hydrocosim.fmus.build as build
    from hydrocosim.unit.fmu_sets import built_fmus

    monkeypatch.setenv("HYDROCOSIM_FMU_DIR", str(tmp_path / "cache"))
    events: list[object] = []

    def fake_build(out, fmi):
        events.append("built")
        return {"Shafting": Path(out)}

    monkeypatch.setattr(build, "build_fmus", fake_build)
    with phases.listening(events.append):
        built_fmus("pythonfmu", 2)
    start, built, end = events
    assert isinstance(start, phases.PhaseEvent) and start.state == "start"
    assert start.name == phases.BUILD_FMUS and built == "built"
    assert isinstance(end, phases.PhaseEvent) and end.state == "end" and end.ok
    folder = build.default_fmu_dir(2)
    assert start.detail.startswith(
        f"building the pythonfmu FMUs (FMI 2) from the sources into {folder}"
    )


def test_the_reference_of_steps_and_the_plots_of_a_run_are_announced(tmp_path):
    events: list[phases.PhaseEvent] = []
    path = write(tmp_path, LOAD_STEP.replace("end_time = 0.5", "end_time = 0.2"))
    with phases.listening(events.append):
        study = api.steps(path, "10,20ms", schemes=["jacobi"])
    starts = [e for e in events if e.state == "start" and e.name != phases.BUILD_FMUS]
    assert study.rows and [e.name for e in starts][:1] == [phases.REFERENCE]
    assert "monolithic reference" in starts[0].detail and "t = 0.2 s" in starts[0].detail
    events.clear()
    with phases.listening(events.append):
        out = run_scenario(
            write(tmp_path, CLOSURE, "c.toml"),
            None,
            tmp_path / "out",
            fmu_paths=MOCK_PATHS,
            factory=mock_factory(),
        )
    assert [(e.name, e.state) for e in events] == [(phases.PLOTS, "start"), (phases.PLOTS, "end")]
    assert out.complete and events[0].detail == "writing the plots and report.html"
    assert (tmp_path / "out" / "report.html").is_file()


def test_the_command_line_shows_each_phase_as_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(
        api,
        "run_scenario",
        functools.partial(run_scenario, fmu_paths=MOCK_PATHS, factory=mock_factory()),
    )
    path = write(tmp_path, CLOSURE, "c.toml")
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().err
    assert "hydrocosim: writing the plots and report.html ...\n" in err
    assert "hydrocosim: writing the plots and report.html: done in " in err
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-plots"]) == 0
    assert "hydrocosim: writing report.html ...\n" in capsys.readouterr().err
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    assert "hydrocosim: writing" not in capsys.readouterr().err
