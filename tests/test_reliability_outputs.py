"""A completed result is never destroyed or mixed.

An output folder is written as a whole (staged beside it, swapped in with one rename), locked
against a second writer, refused when it holds another scenario's results (unless --force) or
files hydrocosim did not write; every output path is checked before the first FMU starts;
SIGTERM and SIGHUP end a run as Ctrl-C does, leaving no temporary file or folder behind."""

from __future__ import annotations

import functools
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from orchestrator_mocks import MOCK_PATHS, mock_factory
from reliability_support import CLOSURE, LOAD_STEP, write

from hydrocosim import api, cli, results
from hydrocosim.unit.runner import run_scenario

REPO = Path(__file__).resolve().parents[1]


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _leftovers(parent: Path) -> list[str]:
    """Hidden entries beside the output folders: staging folders, locks, temporaries."""
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


class Recording:
    """A mock factory that records the blocks set up (instantiated: an FMU 'starting'; reading
    a model description is not starting it)."""

    def __init__(self, overrides=None) -> None:
        self.made: list[str] = []
        self._factory = mock_factory(overrides or {})

    def __call__(self, name, path):
        sim = self._factory(name, path)
        setup = sim.setup

        def recorded(*args, **kwargs):
            self.made.append(name)
            return setup(*args, **kwargs)

        sim.setup = recorded
        return sim


def _cli_with_mocks(monkeypatch, factory) -> None:
    monkeypatch.setattr(
        api, "run_scenario", functools.partial(run_scenario, fmu_paths=MOCK_PATHS, factory=factory)
    )


def _run(path, out, factory=None, overrides=None, **kw):
    return run_scenario(
        path,
        overrides,
        out_dir=out,
        fmu_paths=MOCK_PATHS,
        factory=factory or mock_factory(),
        **kw,
    )


# -- a failed run never destroys a complete result ------------------------------
def test_a_failing_run_keeps_the_complete_result_it_replaces(tmp_path):
    path = write(tmp_path, LOAD_STEP)
    out = tmp_path / "out" / "x"
    first = _run(path, out, plots=True)
    assert first.complete and (out / "timeseries.png").is_file()
    before = _snapshot(out)
    failing = mock_factory({"Shafting": {"fail_at": 0.0, "fail_kind": "error"}})
    second = _run(path, out, failing, plots=False)
    assert not second.complete
    # the folder holds the new (incomplete) set only: no plot of the old run beside it
    assert sorted(p.name for p in out.iterdir()) == [
        "report.html",
        "results.csv",
        "results.json",
        "results.parquet",
        "summary.json",
    ]
    assert json.loads((out / "summary.json").read_text())["complete"] is False
    # and the complete set is kept, byte for byte
    assert second.previous == tmp_path / "out" / "x.previous"
    assert _snapshot(second.previous) == before
    # a second failure keeps that complete set (not the incomplete one it replaces)
    third = _run(path, out, failing, plots=False)
    assert not third.complete and _snapshot(tmp_path / "out" / "x.previous") == before
    # a complete run replaces everything, .previous included
    assert _run(path, out, plots=False).complete
    assert not (tmp_path / "out" / "x.previous").exists()
    assert _leftovers(tmp_path / "out") == []


# -- a set is replaced as a whole or not at all ---------------------------------
def test_a_write_that_dies_half_way_leaves_the_previous_set_whole(tmp_path, monkeypatch):
    path = write(tmp_path, LOAD_STEP)
    out = tmp_path / "x"
    _run(path, out, plots=False)
    before = _snapshot(out)

    def dying(*args, **kwargs):  # after results.csv and results.json were written
        raise KeyboardInterrupt

    monkeypatch.setattr(results, "write_parquet", dying)
    with pytest.raises(KeyboardInterrupt):  # a rerun with another step: other numbers
        _run(path, out, plots=False, overrides={"coupling.step": 0.005})
    assert _snapshot(out) == before  # not a new CSV beside the old Parquet
    assert _leftovers(tmp_path) == []  # the staging folder and the lock are gone


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_a_writer_killed_with_sigkill_leaves_the_previous_set_whole(tmp_path):
    path = write(tmp_path, LOAD_STEP)
    out = tmp_path / "x"
    _run(path, out, plots=False)
    before = _snapshot(out)
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: write a new set, stop in the middle, wait to be killed
        try:
            os.close(read_end)

            def stuck(*args, **kwargs):
                os.write(write_end, b"x")
                time.sleep(60)

            results.write_parquet = stuck
            _run(path, out, plots=False)
        finally:
            os._exit(0)
    os.close(write_end)
    try:
        assert os.read(read_end, 1) == b"x"
        assert any(n.startswith(".x.partial-") for n in _leftovers(tmp_path))
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        os.close(read_end)
    assert _snapshot(out) == before
    # the next writer finds the dead one's staging folder and removes it
    assert _run(path, out, plots=False).complete
    assert _leftovers(tmp_path) == []


# -- one writer at a time ---------------------------------------------------------
def test_a_second_writer_is_refused_with_exit_2_before_any_fmu_starts(
    tmp_path, monkeypatch, capsys
):
    path = write(tmp_path, CLOSURE)
    out = tmp_path / "out"
    # another process writes into the folder (holds its lock)
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from hydrocosim.results import ResultFolder\n"
            "with ResultFolder(sys.argv[1]):\n"
            "    print('locked', flush=True); time.sleep(60)",
            str(out),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        factory = Recording()
        _cli_with_mocks(monkeypatch, factory)
        code = cli.main(["run", str(path), "--out", str(out), "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2, err
        assert f"{out}: --out: is being written by another hydrocosim run (process" in err
        assert str(holder.pid) in err
        assert factory.made == []  # nothing was loaded
    finally:
        holder.kill()
        holder.wait()
    # the lock of a killed writer is released with it
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress", "--no-plots"]) == 0


def test_the_api_gives_the_same_guarantees(tmp_path, built_fmus):
    """``hydrocosim.run(out=...)``: locked, checked, written as a whole, like the CLI."""
    import hydrocosim
    from hydrocosim.results import OutputError, ResultFolder

    path = write(tmp_path, CLOSURE)
    out = tmp_path / "out"
    with ResultFolder(out), pytest.raises(OutputError) as err:
        hydrocosim.run(path, out=out, fmu_paths=built_fmus)
    assert err.value.exit_code == 2 and "another hydrocosim run" in str(err.value)
    assert str(err.value).startswith(f"{out}: out: is being written by another hydrocosim run")
    first = hydrocosim.run(path, out=out, fmu_paths=built_fmus, plots=False)
    assert first.complete and first.out_dir == out
    other = write(tmp_path, LOAD_STEP, "other.toml")
    with pytest.raises(OutputError, match="holds the results of another scenario"):
        hydrocosim.run(other, out=out, fmu_paths=built_fmus)
    assert hydrocosim.run(other, out=out, fmu_paths=built_fmus, force=True).complete
    assert _leftovers(tmp_path) == []


@pytest.mark.parametrize("ending", ["complete", "fmu failure", "interrupt", "bad parameter"])
def test_the_fmus_temporary_folders_are_removed_on_every_way_out(
    tmp_path, built_fmus, monkeypatch, ending
):
    import tempfile

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))  # where fmpy unpacks the FMUs
    text = {
        "complete": CLOSURE,
        "fmu failure": CLOSURE + "\n[parameters]\nc_s = 2.0e-4\n",  # fails initialisation
        "interrupt": CLOSURE,
        "bad parameter": CLOSURE + '\n[fmus]\nShafting = "{bad}"\n',
    }[ending]
    if ending == "bad parameter":  # an FMU that loads, then refuses its parameters
        import zipfile

        bad = tmp_path / "bad.fmu"
        with zipfile.ZipFile(built_fmus["Shafting"]) as zin, zipfile.ZipFile(bad, "w") as z:
            for info in zin.infolist():
                data = zin.read(info.filename)
                if info.filename == "modelDescription.xml":
                    data = data.replace(b'name="m1"', b'name="m1_renamed"')
                z.writestr(info, data)
        text = text.format(bad=bad)
    progress = None
    if ending == "interrupt":  # Ctrl-C between two steps, the run under way

        def progress(k, n):
            if k > 0:
                raise KeyboardInterrupt

    path = write(tmp_path, text)
    try:
        out = run_scenario(
            path, out_dir=tmp_path / "out", fmu_paths=built_fmus, plots=False, progress=progress
        )
        assert out.complete is (ending == "complete")
    except Exception as exc:  # bad input found once the FMUs are loaded
        assert ending == "bad parameter" and exc.exit_code == 2, exc
    assert list(tmp.iterdir()) == []


# -- another scenario's results are not mixed in -------------------------------
def test_a_folder_of_another_scenario_is_refused_unless_forced(tmp_path, monkeypatch, capsys):
    closure, load = write(tmp_path, CLOSURE, "case-1.1.toml"), write(tmp_path, LOAD_STEP, "d5.toml")
    out = tmp_path / "d"
    factory = Recording()
    _cli_with_mocks(monkeypatch, factory)
    assert cli.main(["run", str(closure), "--out", str(out), "--no-progress"]) == 0
    before = _snapshot(out)
    assert "timeseries.png" in before
    factory.made.clear()
    args = ["run", str(load), "--no-plots", "--out", str(out), "--no-progress"]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert "holds the results of another scenario (case '1.1' from case-1.1.toml, content " in err
    assert "use --force" in err
    assert factory.made == [] and _snapshot(out) == before
    assert cli.main([*args, "--force"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "report.html",
        "results.csv",
        "results.json",
        "results.parquet",
        "summary.json",
    ]
    assert json.loads((out / "summary.json").read_text())["case"] == "load-5"


def test_a_folder_with_other_files_is_never_replaced(tmp_path):
    from hydrocosim.results import OutputError

    path = write(tmp_path, CLOSURE)
    out = tmp_path / "notes"
    out.mkdir()
    (out / "thesis.tex").write_text("months of work")
    for force in (False, True):
        with pytest.raises(OutputError, match="holds files that are not hydrocosim results"):
            _run(path, out, force=force)
    assert (out / "thesis.tex").read_text() == "months of work"
    with pytest.raises(OutputError, match="holds the input"):
        _run(path, tmp_path)  # the scenario's own folder


# -- the input is never an output ------------------------------------------------
def test_the_scenario_is_never_overwritten_by_export_or_json(tmp_path, monkeypatch, capsys):
    path = write(tmp_path, CLOSURE, "X.toml")
    text = path.read_text()
    assert cli.main(["export", str(path), "-o", str(path)]) == 2
    assert f"{path}: -o: is the input scenario itself" in capsys.readouterr().err
    factory = Recording()
    _cli_with_mocks(monkeypatch, factory)
    code = cli.main(
        ["run", str(path), "--json", str(path), "--out", str(tmp_path / "o"), "--no-progress"]
    )
    assert code == 2
    assert f"{path}: --json: is the input scenario itself" in capsys.readouterr().err
    assert path.read_text() == text and factory.made == []


# -- outputs checked before the first FMU starts --------------------------------
def _unwritable(tmp_path: Path) -> Path:
    if os.geteuid() == 0:  # root writes anywhere a mode allows: take a place no one can
        return Path("/proc/hydrocosim-no-such-folder/out")
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    return folder / "out"


@pytest.mark.parametrize(
    "case",
    [
        "out-is-a-file",
        "out-under-a-file",
        "out-unwritable",
        "json-is-a-folder",
        "json-under-a-file",
        "json-in-out",
        "duplicated-output",
        "unknown-output",
    ],
)
def test_bad_outputs_are_refused_before_the_first_fmu_starts(tmp_path, monkeypatch, capsys, case):
    scenario = CLOSURE
    if case == "duplicated-output":
        scenario += '\n[output]\nvariables = ["Shafting.speed", "Shafting.x1", "Shafting.speed"]\n'
    if case == "unknown-output":
        scenario += '\n[output]\nvariables = ["Shafting.speed", "Shafting.spede"]\n'
    path = write(tmp_path, scenario)
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    out, json_out = tmp_path / "out", tmp_path / "r.json"
    expected = {
        "out-is-a-file": (a_file, "--out", "is a file; expected a folder"),
        "out-under-a-file": (a_file / "sub", "--out", f"{a_file} is a file"),
        "out-unwritable": (_unwritable(tmp_path), "--out", "cannot create it"),
        "json-is-a-folder": (tmp_path, "--json", "is a folder; expected a file name"),
        "json-under-a-file": (a_file / "r.json", "--json", f"{a_file} is a file"),
        "json-in-out": (out / "r.json", "--json", "is inside the output folder"),
        "duplicated-output": (path, "output.variables", "'Shafting.speed' is listed twice"),
        "unknown-output": (path, "output.variables", "got 'Shafting.spede'"),
    }[case]
    target, option, message = expected
    if option == "--out":
        out = target
    elif option == "--json":
        json_out = target
    factory = Recording()
    _cli_with_mocks(monkeypatch, factory)
    code = cli.main(["run", str(path), "--out", str(out), "--json", str(json_out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert f"{target}: {option}: " in err and message in err, err
    assert factory.made == []  # before the first FMU started
    assert not out.exists() or out == a_file or (out.is_dir() and not any(out.iterdir()))


# -- SIGTERM and SIGHUP end a run as Ctrl-C does ---------------------------------
@pytest.mark.parametrize("signame", ["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_write_the_partial_results_and_leave_nothing_behind(
    tmp_path, built_fmus, signame
):
    """A real run in a real process, ended by a real signal."""
    signum = getattr(signal, signame, None)
    if signum is None:
        pytest.skip(f"no {signame} on this platform")
    path = write(
        tmp_path,
        LOAD_STEP.replace("end_time = 0.5", "end_time = 300.0").replace("time = 0.2", "time = 1.0"),
    )
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = tmp_path / "res" / "x"
    fmus = json.dumps({b: str(p) for b, p in built_fmus.items()})
    code = (
        "import json, sys, functools; from pathlib import Path; from hydrocosim import api, cli; "
        "from hydrocosim.unit.runner import run_scenario; "
        "paths = {b: Path(p) for b, p in json.loads(sys.argv[1]).items()}; "
        "api.run_scenario = functools.partial(run_scenario, fmu_paths=paths); "
        "sys.exit(cli.main(sys.argv[2:]))"
    )
    env = {**os.environ, "TMPDIR": str(tmp), "MPLBACKEND": "Agg"}
    args = [sys.executable, "-c", code, fmus, "run", str(path), "--out", str(out)]
    proc = subprocess.Popen(
        [*args, "--no-plots", "--json", str(tmp_path / "r.json")],  # progress bar on stderr
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    err: list[str] = []
    reader = threading.Thread(target=lambda: err.extend(iter(lambda: proc.stderr.read(1), "")))
    reader.start()
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            done = re.findall(r"(\d+)/30000", "".join(err))
            if done and int(done[-1]) > 0:
                break  # stepping
            time.sleep(0.05)
        assert proc.poll() is None, "".join(err)
        assert len(list(tmp.iterdir())) == 3  # the three FMUs unpacked into TMPDIR
        proc.send_signal(signum)
        proc.wait(timeout=60)
        stdout = proc.stdout.read()
    finally:
        proc.kill()
        reader.join(timeout=10)
    stderr = "".join(err)
    assert proc.returncode == 1, stderr
    assert "INCOMPLETE, results up to t = " in stdout, stdout
    assert f"interrupted by {signame} at t = " in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and f"by {signame}" in summary["error"]
    frame, meta = results.read_csv(out / "results.csv")
    assert meta["complete"] is False and len(frame) > 10
    assert frame["time"].iloc[-1] == pytest.approx(summary["last_time"])
    assert pd.read_parquet(out / "results.parquet").shape == frame.shape
    assert json.loads((tmp_path / "r.json").read_text())[0]["complete"] is False
    assert list(tmp.iterdir()) == []  # the FMUs' temporary folders are gone
    assert _leftovers(tmp_path / "res") == []  # no staging folder, lock or .tmp
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith((".tmp", ".partial"))]


def test_an_ignored_sighup_stays_ignored():
    """``nohup hydrocosim run ...``: closing the terminal must not end the run."""
    from hydrocosim.signals import deferred_interrupts, interrupts_raise

    sighup = getattr(signal, "SIGHUP", None)
    if sighup is None:
        pytest.skip("no SIGHUP on this platform")
    previous = signal.signal(sighup, signal.SIG_IGN)
    try:
        with interrupts_raise(), deferred_interrupts() as pending:
            assert signal.getsignal(sighup) is signal.SIG_IGN
            signal.raise_signal(sighup)
            assert not pending
            assert signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, None)
        assert signal.getsignal(sighup) is signal.SIG_IGN
    finally:
        signal.signal(sighup, previous)
