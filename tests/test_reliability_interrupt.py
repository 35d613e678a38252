"""Interrupted runs: Ctrl-C writes the partial results, marked incomplete; results are
written atomically, so an interrupted write (Ctrl-C, kill) never leaves a truncated file that
looks complete. Tested in process (background processes here may ignore SIGINT)."""

from __future__ import annotations

import functools
import json
import os
import signal
import threading
import time

import numpy as np
import pandas as pd
import pytest
from orchestrator_mocks import MOCK_PATHS, governor_servo, mock_factory
from reliability_support import CLOSURE, write

from hydrocosim import api, cli, results
from hydrocosim.errors import RunInterrupted
from hydrocosim.unit.runner import run_scenario

pytestmark = pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(),
    reason="signals are delivered to the main thread only",
)


def _ctrl_c_factory(at: float, presses: int = 1):
    """Mock blocks; the governor's step from ``at`` sends SIGINT to this process ``presses``
    times, as a user pressing Ctrl-C in the terminal would."""
    sent = {"n": 0}

    def factory(name, path):
        if name != "GovernorServo":
            return mock_factory()(name, path)
        sim = governor_servo()
        step = sim.step_fn

        def pressing(t, dt, s, u, p):
            if t >= at - 1e-9 and not sent["n"]:
                for _ in range(presses):
                    sent["n"] += 1
                    signal.raise_signal(signal.SIGINT)
            return step(t, dt, s, u, p)

        sim.step_fn = pressing
        return sim

    return factory


def _assert_partial(out, last_time: float) -> None:
    err = out.result.error
    assert isinstance(err, RunInterrupted) and not out.result.complete
    assert str(err) == f"interrupted at t = {last_time:.6g} s"
    frame = out.result.frame
    assert frame["time"].iloc[-1] == pytest.approx(last_time)
    assert np.isfinite(frame.to_numpy()).all()
    summary = json.loads(out.files["summary"].read_text())
    assert summary["complete"] is False and summary["error"] == str(err)
    for kind in ("csv", "parquet"):
        data, meta = getattr(results, f"read_{kind}")(out.files[kind])
        assert meta["complete"] is False and meta["error"] == str(err)
        pd.testing.assert_frame_equal(data, frame, check_exact=True)


def test_ctrl_c_stops_between_steps_and_writes_the_partial_results(tmp_path):
    handler = signal.getsignal(signal.SIGINT)
    out = run_scenario(
        write(tmp_path, CLOSURE),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=MOCK_PATHS,
        factory=_ctrl_c_factory(0.05),
    )
    # the step from 0.05 s finished (the flag is checked between steps): 0.06 s is kept
    _assert_partial(out, 0.06)
    assert signal.getsignal(signal.SIGINT) is handler  # the handler is restored


def test_second_ctrl_c_interrupts_at_once_and_still_keeps_the_results(tmp_path):
    out = run_scenario(
        write(tmp_path, CLOSURE),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=MOCK_PATHS,
        factory=_ctrl_c_factory(0.05, presses=2),
    )
    _assert_partial(out, 0.05)  # inside the step from 0.05 s: 0.05 s is the last good point


def test_keyboard_interrupt_raised_inside_a_block_keeps_the_results(tmp_path):
    out = run_scenario(
        write(tmp_path, CLOSURE),
        out_dir=tmp_path / "out",
        plots=False,
        fmu_paths=MOCK_PATHS,
        factory=mock_factory({"Shafting": {"fail_at": 0.07, "fail_kind": "interrupt"}}),
    )
    _assert_partial(out, 0.07)


def test_cli_ctrl_c_exits_1_with_the_partial_results(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(
        api,
        "run_scenario",
        functools.partial(run_scenario, fmu_paths=MOCK_PATHS, factory=_ctrl_c_factory(0.05)),
    )
    out = tmp_path / "out"
    code = cli.main(
        ["run", str(write(tmp_path, CLOSURE)), "--out", str(out), "--no-progress", "--no-plots"]
    )
    assert code == 1
    stdout = capsys.readouterr().out
    assert "INCOMPLETE" in stdout and "interrupted at t = 0.06 s" in stdout
    frame, meta = results.read_parquet(out / "results.parquet")
    assert meta["complete"] is False and frame["time"].iloc[-1] == pytest.approx(0.06)


# -- atomic writes ------------------------------------------------------------------------
def _visible(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))


def test_ctrl_c_during_a_write_leaves_no_file_and_no_temporary(tmp_path):
    frame = pd.DataFrame({"time": np.arange(1000) * 0.01, "Shafting.speed": np.ones(1000)})
    target = tmp_path / "results.csv"

    def interrupted(p):
        p.write_text('# hydrocosim: {"complete": true}\ntime,Shafting.speed\n0.0,1.0\n')
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        results.atomic_write(target, interrupted)
    assert list(tmp_path.iterdir()) == []  # neither the file nor a temporary
    results.write_csv(target, frame, {"complete": False})
    with pytest.raises(KeyboardInterrupt):
        results.atomic_write(target, interrupted)
    back, meta = results.read_csv(target)  # the previous file, whole
    assert meta == {"complete": False} and len(back) == 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv", "results.json"]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_kill_during_a_write_leaves_no_truncated_file_that_looks_complete(tmp_path):
    old = tmp_path / "old.csv"
    results.write_csv(old, pd.DataFrame({"time": [0.0, 0.01]}), {"complete": True})
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: write half of each file, say so, wait to be killed
        try:
            os.close(read_end)

            def half(p):
                with p.open("w") as fh:
                    fh.write('# hydrocosim: {"complete": true}\ntime\n' + "0.0\n" * 5000)
                    fh.flush()
                    os.write(write_end, b"x")
                    time.sleep(30)

            threads = [
                threading.Thread(
                    target=results.atomic_write, args=(tmp_path / n, half), daemon=True
                )
                for n in ("new.csv", "old.csv")
            ]
            for t in threads:
                t.start()
            time.sleep(30)
        finally:
            os._exit(0)
    os.close(write_end)
    try:
        got = b""
        deadline = time.monotonic() + 20
        while len(got) < 2 and time.monotonic() < deadline:
            got += os.read(read_end, 2)
        assert got == b"xx"
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        os.close(read_end)
    assert _visible(tmp_path) == ["old.csv", "old.json"]  # no new.csv; old.csv not replaced
    frame, meta = results.read_csv(old)
    assert meta == {"complete": True} and len(frame) == 2
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert len(leftovers) == 2 and all(n.endswith(".tmp") for n in leftovers)
