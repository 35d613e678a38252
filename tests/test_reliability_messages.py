"""Messages that name the file and the field, say what happened, and
cannot be turned against the terminal. (The NaN of ``--set T_w=nan``:
test_reliability_ranges.py; an unknown ``[output]`` variable: test_reliability_outputs.py;
an interface swap: test_reliability_interface.py; the suite's file named once:
test_reliability_suite.py.)"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from reliability_support import CLOSURE, write

from hydrocosim import cli
from hydrocosim.errors import ScenarioError
from hydrocosim.unit.runner import run_scenario

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def fmus(built_fmus, monkeypatch):
    paths = built_fmus
    import hydrocosim.fmus.build

    monkeypatch.setattr(hydrocosim.fmus.build, "ensure_fmus", lambda *a, **k: dict(paths))
    return paths


def test_an_fmu_without_a_binary_names_the_file_and_the_field(tmp_path, fmus, capsys):
    bare = tmp_path / "bare.fmu"
    with zipfile.ZipFile(fmus["Shafting"]) as zin, zipfile.ZipFile(bare, "w") as zout:
        for info in zin.infolist():
            if not info.filename.startswith("binaries/"):
                zout.writestr(info, zin.read(info.filename))
    path = write(tmp_path, CLOSURE + f'\n[fmus]\nShafting = "{bare}"\n')
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hydrocosim: error: {path}: fmus.Shafting: expected an FMI 2.0 or ")
    assert f"FMU {bare} has no binary for this platform (binaries/" in err
    assert err.count("\n") == 1 and not (tmp_path / "o").exists()


def test_a_single_step_that_fails_says_where_the_results_end(tmp_path, fmus, capsys):
    """``--step`` = end time: one step, which fails; the message says the results end at the
    last good point and the failure is at the end of the step, without contradiction."""
    path = REPO / "scenarios" / "load" / "decrease-5.toml"
    args = ["run", str(path), "--step", "60", "--out", str(tmp_path / "o"), "--no-progress"]
    args.append("--force")  # past the step-stability guard: the run is to fail
    code = cli.main([*args, "--no-plots"])
    stdout = capsys.readouterr().out
    line = stdout.splitlines()[1]
    assert code == 1, stdout
    assert line.startswith(
        "case load-5 (table1, deviation): INCOMPLETE, results up to t = 0 s "
        "(the last good point): FMU "
    ), line
    assert "stopped at t = 0 s" not in line


def test_a_fifo_as_the_scenario_is_refused_at_once(tmp_path):
    fifo = tmp_path / "case.toml"
    os.mkfifo(fifo)
    proc = subprocess.run(
        [sys.executable, "-m", "hydrocosim.cli", "run", str(fifo), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=60,  # it used to block forever, waiting for a writer
        cwd=REPO,
    )
    assert proc.returncode == 2
    assert proc.stderr == (
        f"hydrocosim: error: {fifo}: (file): cannot read: it is a FIFO; expected a scenario file\n"
    )
    with pytest.raises(ScenarioError, match="it is a folder"):
        run_scenario(tmp_path, write=False)  # a folder neither


@pytest.mark.filterwarnings("error")  # a glyph warning would carry the raw character
def test_control_characters_of_a_case_never_reach_the_terminal(tmp_path, fmus, capsys):
    hostile = "\\u001b[2J\\u001b[31mRED\\u001b[0m\\r\\u202eevil"
    path = write(tmp_path, CLOSURE.replace('case = "1.1"', f'case = "{hostile}"'))
    code = cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 0
    for stream in (captured.out, captured.err):
        assert "\x1b" not in stream and "\r" not in stream and "\u202e" not in stream
    assert "case \\x1b[2J\\x1b[31mRED\\x1b[0m\\x0d\\u202eevil (fit5, per-unit)" in captured.out
    # an FMU's (or anyone's) message too
    from hydrocosim.errors import printable

    assert printable("a\x1b]0;title\x07b\nc\td") == "a\\x1b]0;title\\x07b\nc\td"


# -- the third round: blame the right option, print enough digits, keep the end point ---------


def test_absurd_rotor_speeds_blame_speeds_not_set(tmp_path, capsys):
    """``--speeds 0:1e9:10``: the shaft is not underdamped at 1e8 times rated speed; without any
    ``--set`` the speeds are to blame, and the message says up to where the shaft is
    analysable."""
    out = tmp_path / "r"
    code = cli.main(["rotor", "--speeds", "0:1e9:10", "--out", str(out), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("hydrocosim: error: command line: --speeds: "), err
    assert "--set" not in err and not out.exists()


def test_a_bad_set_on_the_rotor_is_still_blamed_on_set(tmp_path, capsys):
    code = cli.main(["rotor", "--set", "c=1e9", "--out", str(tmp_path / "r"), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("hydrocosim: error: command line: --set: "), err


def test_a_substep_just_over_the_step_prints_enough_digits(tmp_path, fmus, capsys):
    path = write(tmp_path, CLOSURE)
    args = ["run", str(path), "--set", "substep=0.0100000001", "--out", str(tmp_path / "o")]
    assert cli.main([*args, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "no longer than coupling.step = 0.01 s, got 0.0100000001 s" in err, err
    # a range bound: the value is shown to the digits that tell it from the bound
    args[3] = "m1=100000000.5"
    assert cli.main([*args, "--no-progress"]) == 2
    assert "got 100000000.5" in capsys.readouterr().err


def test_a_window_keeps_its_end_point_off_the_binary_grid():
    """t_k = k * 0.01: t_1495 = 14.950000000000001 > 14.95, the law's closing time; the window
    [0, 14.95] keeps it (a tolerance of a fraction of the sample spacing), and no neighbour."""
    from hydrocosim.unit import metrics

    t = np.arange(1601) * 0.01
    assert t[1495] > 14.95
    mask = metrics.window(t, 0.0, 14.95)
    assert mask[1495] and not mask[1496] and mask.sum() == 1496
    x = np.zeros_like(t)
    x[1495] = 1.0
    assert metrics.peak(t, x, 0.0, 14.95) == (1.0, t[1495])
    assert metrics.window(t, t[1495], None)[1494] is np.False_
    start = metrics.window(t, 0.07, None)  # 7 * 0.01 = 0.07 exactly, 0.07 is kept
    assert start[7] and not start[6]


def test_the_closing_time_sample_counts_in_the_law_window(native_fmus):
    """A (2.00 s, 0.731) -> 14.95 s law: the rotor's y amplitude peaks at T_close; the [0, T_close]
    maxima include that sample (0.5735 mm; without it 0.5629 mm)."""
    from hydrocosim.unit.scenario import Scenario

    scenario = Scenario.closure_law(
        [(0.0, 1.0), (2.0, 0.731), (14.95, 0.0)], end_time=15.5, fmus={"kind": "native"}
    )
    out = run_scenario(scenario, write=False)
    assert out.complete
    assert out.summary["rotor_y_max_mm"] == pytest.approx(0.5735, abs=1e-4)
