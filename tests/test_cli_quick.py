"""A quick command line: ``hydrocosim --help`` and ``--version`` load none of the heavy
libraries (numpy, scipy, pandas, matplotlib, fmpy, Dask), and the package's names still import
from ``hydrocosim`` on first use."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import hydrocosim
from hydrocosim.fmus.version import __version__

HEAVY = ("numpy", "scipy", "pandas", "matplotlib", "fmpy", "dask", "pymoo", "pydantic")

PROBE = """
import json, sys
from hydrocosim.cli import main
try:
    main([{arg!r}])
except SystemExit as exc:
    code = exc.code
print(json.dumps({{"code": code, "modules": sorted(sys.modules)}}))
"""


@pytest.mark.parametrize("arg", ["--help", "--version"])
def test_help_and_version_import_no_heavy_library(arg):
    proc = subprocess.run(
        [sys.executable, "-c", PROBE.format(arg=arg)],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    lines = proc.stdout.strip().splitlines()
    result = json.loads(lines[-1])
    assert result["code"] == 0
    loaded = {m.split(".")[0] for m in result["modules"]}
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
    if arg == "--version":
        assert lines[0] == f"hydrocosim {__version__}"
    else:
        assert "sweep" in proc.stdout and "--version" in proc.stdout


def test_every_public_name_imports_from_the_package():
    for name in hydrocosim.__all__:
        assert getattr(hydrocosim, name) is not None, name
    assert set(hydrocosim.__all__) <= set(dir(hydrocosim))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        hydrocosim.nothing  # noqa: B018
    from hydrocosim import Scenario, run
    from hydrocosim.unit.runner import run_scenario
    from hydrocosim.unit.scenario import Scenario as Defined

    assert Scenario is Defined and callable(run) and callable(run_scenario)


def test_phases_reach_the_listener_with_progress_and_an_end_on_failure():
    from hydrocosim import phases

    events: list[phases.PhaseEvent] = []
    with phases.listening(events.append):
        with phases.phase(phases.REFERENCE, "a solve") as p:
            for k in range(1, 201):
                p.advance(k / 200)
        with pytest.raises(RuntimeError), phases.phase(phases.PLOTS, "plots"):
            raise RuntimeError("disk full")
    with phases.phase(phases.PLOTS):  # no listener: nothing to anyone
        pass
    names = [(e.name, e.state) for e in events]
    assert names[0] == (phases.REFERENCE, "start") and names[-1] == (phases.PLOTS, "end")
    progress = [e.fraction for e in events if e.state == "progress"]
    assert 50 <= len(progress) <= 101 and progress == sorted(progress) and progress[-1] > 0.98
    ends = [e for e in events if e.state == "end"]
    assert ends[0].fraction == 1.0 and ends[0].ok and ends[1].ok is False
    assert all(e.elapsed is not None and e.elapsed >= 0 for e in events if e.state != "start")


def test_critical_speeds_are_computed_once_per_set_of_values(monkeypatch, tmp_path):
    from hydrocosim import phases
    from hydrocosim.unit import critical_cache, rotor

    monkeypatch.setattr(critical_cache, "folder", lambda: tmp_path / "critical-speeds")
    rotor._critical_cached.cache_clear()
    events: list[phases.PhaseEvent] = []
    with phases.listening(events.append):
        first = rotor.critical_speeds("table1")
        rotor._critical_cached.cache_clear()  # as a new process: only the disk is left
        again = rotor.critical_speeds("table1")
        rotor._critical_cached.cache_clear()
        other = rotor.critical_speeds("table1", {"k1": 1.2 * 8.5e7})
    computed = [e for e in events if e.name == phases.CRITICAL_SPEEDS and e.state == "start"]
    assert len(computed) == 2  # table1 once, the other stiffness once
    assert again == first and other != first
    assert len(list((tmp_path / "critical-speeds").glob("*.json"))) == 2
    rotor._critical_cached.cache_clear()


def test_command_line_step_takes_a_number_or_adaptive():
    from hydrocosim import cli

    args = cli.build_parser().parse_args(
        ["run", "x.toml", "--step", "adaptive", "--rtol", "1e-4", "--max-step", "0.05"]
    )
    over = cli._overrides(args)
    assert over["coupling.step"] == "adaptive" and over["coupling.rtol"] == 1e-4
    assert over["coupling.max_step"] == 0.05
    assert cli.build_parser().parse_args(["run", "x.toml", "--step", "0.005"]).step == 0.005
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["run", "x.toml", "--step", "fast"])
