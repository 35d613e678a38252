"""An execution in a child process: FMUs that may kill their host (``exit``, ``abort``, a
segmentation fault) or never return, kept away from the process that holds the output folder.

libcosim's proxy-fmu runs each FMU instance in a process of its own and calls it over RPC;
here the whole execution runs in one forked child (no call crosses a process boundary, the
coupling stays as fast as in-process), and the parent only watches:

* the child records the results into a file the parent maps (:class:`SharedRows`), and before
  each FMU call writes which simulator, which call and which time into shared memory (three
  numbers: the cost of the isolation, for packages of other tools only);
* the parent waits; a signal (SIGINT, SIGTERM, SIGHUP) is passed on to the child, which stops
  at the next step boundary and reports; one that has not within :data:`GRACE_S` seconds (an
  FMU that never returns), or a second signal, is killed;
* a child that dies (killed by a signal, or an FMU that called ``exit``) leaves its results up
  to the last communication point it recorded, and the error names the FMU and the call it
  was in. The FMUs' extracted files are in the folder the caller gave (``folder``), which the
  caller removes: nothing is left in TMPDIR.

Where ``fork`` is not there (Windows, macOS' default) or outside the main thread, the
execution runs in this process.
"""

from __future__ import annotations

import contextlib
import json
import multiprocessing
import os
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import FMUError, HydrocosimError, ModelError, RunError, RunInterrupted
from ..signals import deferred_interrupts, signal_name
from .execution import Execution, RunResult
from .observers import TimeSeriesObserver
from .simulator import Simulator
from .watchdog import GRACE_S

CALLS = ("setup", "exit_initialization", "write_inputs", "read_outputs", "do_step", "close")
"""The simulator calls the child marks (their FMI functions: instantiation and initialisation,
leaving it, setting inputs, getting outputs, stepping, terminating)."""
FMI_NAMES = {
    "setup": "instantiation or initialisation",
    "exit_initialization": "leaving initialisation mode",
    "write_inputs": "setting its inputs",
    "read_outputs": "getting its outputs",
    "do_step": "doStep",
    "close": "terminate",
}


def can_isolate() -> bool:
    """Whether :func:`run_isolated` runs in a child process here."""
    return (
        "fork" in multiprocessing.get_all_start_methods()
        and threading.current_thread() is threading.main_thread()
    )


class SharedRows(TimeSeriesObserver):
    """A :class:`TimeSeriesObserver` whose rows live in a file (``rows.f64``, its columns and
    shape in ``rows.json``) that another process maps: what was recorded survives the
    process."""

    def __init__(self, like: TimeSeriesObserver, folder: Path) -> None:
        super().__init__(like.variables, like.interval_steps)
        self.folder = Path(folder)

    def setup(self, simulators: Mapping[str, Simulator], n_steps: int) -> None:
        super().setup(simulators, n_steps)
        shape = self._data.shape
        data = np.memmap(self.folder / "rows.f64", dtype=np.float64, mode="w+", shape=shape)
        data[:] = np.nan
        self._data = data
        (self.folder / "rows.json").write_text(
            json.dumps({"columns": self.columns, "shape": list(shape)})
        )


def read_rows(folder: Path, rows: int | None = None) -> pd.DataFrame:
    """The rows a child recorded (``rows`` of them, or those with a time), as a frame."""
    header = json.loads((folder / "rows.json").read_text())
    shape = tuple(header["shape"])
    data = np.array(np.memmap(folder / "rows.f64", dtype=np.float64, mode="r", shape=shape))
    main = data[:-1]  # the last row is the spare one of an off-grid last point
    if rows is None:
        done = np.isfinite(main[:, 0])
        rows = int(np.argmin(done)) if not done.all() else len(main)
    return pd.DataFrame(main[:rows], columns=header["columns"])


def _mark(sim: Simulator, index: int, slot: Any) -> None:
    """Make each call of ``sim`` note (index, call, time) in ``slot`` first."""
    for code, call in enumerate(CALLS):
        method = getattr(sim, call)

        def marked(*args: Any, _m: Callable = method, _c: int = code, **kwargs: Any) -> Any:
            slot[0], slot[1] = index, _c
            if args and isinstance(args[0], float) and _c in (0, 4):
                slot[2] = args[0]
            return _m(*args, **kwargs)

        setattr(sim, call, marked)


def _child(execution: Execution, conn: Any, slot: Any, folder: Path) -> None:
    code = 0
    try:
        work = folder / "tmp"
        work.mkdir(exist_ok=True)
        tempfile.tempdir = str(work)  # the FMUs unpack here, which the parent removes
        shared = SharedRows(execution.observer, folder)
        execution.observer = shared
        execution.observers[0] = shared
        for i, sim in enumerate(execution.simulators.values()):
            _mark(sim, i, slot)
        # every FMU call through the marked methods: not the C step loop, which calls the
        # FMUs itself (the packages of other tools pay for knowing which call killed them)
        execution.algorithm.use_kernel = False
        try:
            result = execution.run()
        except HydrocosimError as exc:  # bad input found while loading
            conn.send({"raise": type(exc).__name__, "message": str(exc)})
            return
        error = result.error
        conn.send(
            {
                "complete": result.complete,
                "error": None if error is None else type(error).__name__,
                "message": result.message,
                "time": getattr(error, "time", None),
                "signal": getattr(error, "signal", None),
                "rows": shared._row,
                "steps_done": result.steps_done,
                "messages": result.messages,
                "end_reason": result.end_reason,
            }
        )
    except BaseException as exc:  # the parent reports it; the child never goes on
        with contextlib.suppress(Exception):
            conn.send({"raise": "RunError", "message": f"{type(exc).__name__}: {exc}"})
        code = 1
    finally:
        with contextlib.suppress(Exception):
            conn.close()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)  # nothing of the parent's (atexit, finalisers) runs here


def run_isolated(execution: Execution, folder: Path, grace: float = GRACE_S) -> RunResult:
    """Run ``execution`` in a child process (see the module docstring); ``folder`` (empty,
    removed by the caller) holds the recorded rows and the FMUs' extracted files."""
    if not can_isolate():
        return execution.run()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    execution._bind()  # the outputs and units are known here too
    ctx = multiprocessing.get_context("fork")
    slot = ctx.RawArray("d", [-1.0, -1.0, execution.start])
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(execution, send, slot, folder), daemon=True)
    child.start()
    send.close()
    message, signum, killed = _wait(child, receive, grace)
    with contextlib.suppress(Exception):
        receive.close()
    return _result(execution, folder, message, slot, child, signum, killed, grace)


def _wait(child: Any, receive: Any, grace: float) -> tuple[dict | None, int | None, bool]:
    """Wait for the child's report; pass a signal on, kill a child that does not answer it
    in time. Returns (report or None, the signal, whether the child was killed)."""
    message: dict | None = None
    signum: int | None = None
    deadline: float | None = None
    killed = False
    with deferred_interrupts() as pending:
        try:
            while True:
                if receive.poll(0.05):
                    try:
                        message = receive.recv()
                    except (EOFError, OSError):
                        message = None
                    break
                if not child.is_alive() and not receive.poll(0.05):
                    break
                if pending and deadline is None:
                    signum = pending.signum
                    with contextlib.suppress(ProcessLookupError):
                        os.kill(child.pid, signal.SIGTERM)
                    deadline = time.monotonic() + grace
                if deadline is not None and time.monotonic() > deadline:
                    killed = True
                    break
        except KeyboardInterrupt:  # a second signal: at once
            killed = True
            signum = signum or signal.SIGINT
    if killed:
        with contextlib.suppress(ProcessLookupError):
            os.kill(child.pid, signal.SIGKILL)
    child.join(timeout=10)
    return message, signum, killed


def _result(
    execution: Execution,
    folder: Path,
    message: dict | None,
    slot: Any,
    child: Any,
    signum: int | None,
    killed: bool,
    grace: float,
) -> RunResult:
    names = list(execution.simulators)
    index, call = int(slot[0]), int(slot[1])
    busy = names[index] if 0 <= index < len(names) else "?"
    what = FMI_NAMES[CALLS[call]] if 0 <= call < len(CALLS) else "a call"
    has_rows = (folder / "rows.json").exists()
    if message is not None and "raise" in message:
        kind = ModelError if message["raise"] == "ModelError" else RunError
        if kind is ModelError:
            raise ModelError(message["message"])
        frame = read_rows(folder) if has_rows else execution.observer.to_frame()
        t = float(frame["time"].iloc[-1]) if len(frame) else execution.start
        return _incomplete(execution, frame, RunError(t, message["message"]))
    if message is not None:
        frame = read_rows(folder, message["rows"])
        error: HydrocosimError | None = None
        if message["error"] is not None:
            error = _rebuilt(message, busy)
        return RunResult(
            frame=frame,
            complete=bool(message["complete"]),
            error=error,
            n_steps=execution.n_steps,
            steps_done=int(message["steps_done"]),
            messages=message["messages"],
            end_reason=message["end_reason"],
        )
    frame = read_rows(folder) if has_rows else execution.observer.to_frame()
    t = float(slot[2])
    if killed:
        error = RunInterrupted(float(frame["time"].iloc[-1]) if len(frame) else t, signum)
        error.args = (
            f"{error}: FMU {busy} did not return from {what} within {grace:g} s, its process "
            "was ended",
        )
    else:
        code = child.exitcode
        how = (
            f"killed by {signal_name(-code)}" if code is not None and code < 0
            else f"exit status {code}"
        )  # fmt: skip
        error = FMUError(busy, t, f"ended the process running it ({how}) in {what}")
    return _incomplete(execution, frame, error)


def _incomplete(execution: Execution, frame: pd.DataFrame, error: HydrocosimError) -> RunResult:
    done = max(len(frame) - 1, 0)
    return RunResult(frame, False, error, execution.n_steps, done)


def _rebuilt(message: dict, busy: str) -> HydrocosimError:
    """The child's error, in this process (its message as it was)."""
    t = float(message["time"]) if message.get("time") is not None else 0.0
    kind = message["error"]
    if kind == "RunInterrupted":
        return RunInterrupted(t, message.get("signal"))
    out: HydrocosimError = RunError(t, "") if kind == "RunError" else FMUError(busy, t, "")
    out.args = (message["message"],)
    return out
