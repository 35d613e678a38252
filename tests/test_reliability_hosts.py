"""Runs that always end. A package whose FMU calls ``exit(0)``, ``abort()``, writes through a
null pointer or never returns from ``fmi2DoStep`` (tests/misbehaving_fmu): ``hydrocosim run``
exits with status 1 and a line naming the FMU, within 10 s of SIGTERM for the hanging one, the
results up to the last good point written, and nothing left in TMPDIR or beside the output.
A scenario run inside one FMU call that takes minutes ends within 10 s of SIGTERM too (the
watchdog of hydrocosim.cosim.watchdog). Each run is a real process; the tests end them."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from crash_support import crash_package

ROOT = Path(__file__).resolve().parents[1]
CLOSURE = ROOT / "scenarios" / "closure" / "fit5" / "case-1.1.toml"


def start(args: list[str], tmp: Path) -> subprocess.Popen:
    tmp.mkdir(exist_ok=True)
    env = {**os.environ, "TMPDIR": str(tmp), "MPLBACKEND": "Agg"}
    return subprocess.Popen(
        [sys.executable, "-m", "hydrocosim.cli", *args, "--no-progress"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own group: the test can end it whole
    )


def finish(proc: subprocess.Popen, timeout: float) -> tuple[int, str]:
    try:
        out, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, out + err


def assert_nothing_left(tmp: Path, out: Path) -> None:
    assert list(tmp.iterdir()) == [], list(tmp.iterdir())
    beside = sorted(p.name for p in out.parent.iterdir())  # no lock, no staging folder
    assert beside == sorted([out.name, tmp.name]), beside


@pytest.mark.parametrize(
    "mode, how",
    [("exit", "exit status 0"), ("abort", "killed by SIGABRT"), ("segfault", "killed by SIGSEGV")],
)
def test_an_fmu_that_kills_its_host_is_a_failure_naming_it(mode, how, tmp_path):
    """It was exit 0 with no output (exit), or 134/139 with no message, the lock, the staging
    folder and the unpacked FMUs left behind."""
    pkg = crash_package(tmp_path / "pkg", mode)
    run = tmp_path / "run"
    run.mkdir()
    out = run / "out"
    code, text = finish(start(["run", str(pkg), "--out", str(out)], run / "tmp"), 120)
    assert code == 1, text
    line = f"FMU Bomb at t = 1 s: ended the process running it ({how}) in doStep"
    assert [x for x in text.splitlines() if "FMU Bomb" in x] == [
        f"INCOMPLETE, results up to t = 1 s (the last good point): {line}"
    ], text
    frame = pd.read_csv(out / "results.csv")
    assert len(frame) == 101 and frame["time"].iloc[-1] == 1.0  # up to the last good point
    assert_nothing_left(run / "tmp", out)


def test_an_fmu_that_never_returns_ends_within_10_s_of_sigterm(tmp_path):
    """It ignored SIGTERM, a second SIGTERM and SIGINT, and left its lock and staging folder."""
    pkg = crash_package(tmp_path / "pkg", "hang")
    run = tmp_path / "run"
    run.mkdir()
    out = run / "out"
    proc = start(["run", str(pkg), "--out", str(out)], run / "tmp")
    time.sleep(4.0)  # the package unpacked, 100 steps done, the Bomb in its doStep at t = 1 s
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    t0 = time.monotonic()
    code, text = finish(proc, 30)
    took = time.monotonic() - t0
    assert took < 10.0, f"{took:.1f} s"
    assert code == 1, text
    assert "interrupted by SIGTERM at t = 1 s: FMU Bomb did not return from doStep within 3 s" \
        in text  # fmt: skip
    assert len(pd.read_csv(out / "results.csv")) == 101
    assert_nothing_left(run / "tmp", out)


def test_a_scenario_run_inside_one_long_fmu_call_ends_within_10_s_of_sigterm(tmp_path, native_fmus):
    """``substep = 1e-9``: each doStep of 10 ms takes 1e7 RK4 substeps (20 s or more); the run
    used to end only when the call returned (91 s after SIGTERM for 1e-8). The watchdog writes
    the results of t = 0 after 3 s, removes the unpacked FMUs and the lock, exits 1."""
    run = tmp_path / "run"
    run.mkdir()
    out = run / "out"
    args = ["run", str(CLOSURE), "--fmus", "native", "--set", "substep=1e-9", "--force"]
    proc = start([*args, "--out", str(out)], run / "tmp")
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list((run / "tmp").glob("*"))) < 3:
        time.sleep(0.1)  # until the three FMUs are unpacked, then into the first step
    time.sleep(5.0)  # loaded and initialised (well under a second idle), inside the first step
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    t0 = time.monotonic()
    code, text = finish(proc, 30)
    took = time.monotonic() - t0
    assert took < 10.0, f"{took:.1f} s"
    assert code == 1, text
    assert "hydrocosim: error: interrupted by SIGTERM at t = 0 s: FMU " in text, text
    assert "did not return from its call within 3 s; the results up to t = 0 s are in " in text
    frame = pd.read_csv(out / "results.csv")
    assert list(frame["time"]) == [0.0]
    assert_nothing_left(run / "tmp", out)
