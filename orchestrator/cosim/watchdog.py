"""A run that always ends: a watchdog for SIGINT, SIGTERM and SIGHUP while the main thread may
be inside one long FMU call.

A Python signal handler runs only between two bytecodes of the main thread: while it waits
inside an FMU call (a ctypes call of ``fmi2DoStep`` that takes minutes, or never returns) the
handler of :mod:`hydrocosim.signals` is not even called, and the run cannot stop at the next
step boundary. The C-level handler still writes the signal's number to Python's wakeup file
descriptor (:func:`signal.set_wakeup_fd`) at once: :class:`Watchdog` reads it in a thread of its
own (blocked on a pipe for the whole run, nothing per step; ctypes releases the GIL during the
FMU's call, pythonfmu's interpreter releases it every few milliseconds).

When a signal arrives the watchdog gives the main thread :data:`GRACE_S` seconds to reach a
step boundary and end the run itself (:meth:`Watchdog.settle`, called once, when the stepping
stops; after a second signal :data:`SECOND_GRACE_S`). If it does not, the watchdog ends it:
``rescue(signum)`` writes the results computed so far and cleans up (lock, staging folder,
the FMUs' extracted files, without calling the FMU that is busy), its line goes to stderr and
the process exits with status 1. The run thus ends within :data:`GRACE_S` seconds of the
signal, plus the writing of its files (no plots: a second or two).

Outside the main thread (a study's worker) there is no signal to watch: the watchdog does
nothing.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import sys
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ..signals import INTERRUPT_SIGNALS, signal_name

GRACE_S = 3.0
"""Seconds the main thread has, after a signal, to reach a step boundary before the watchdog
ends the run."""

SECOND_GRACE_S = 0.5
"""Seconds left to the main thread after a second signal."""

Rescue = Callable[[int], str]
"""``rescue(signum)``: write what was computed, clean up, return the line to print."""


class Watchdog:
    """See the module docstring; a context manager around the run."""

    def __init__(self, rescue: Rescue, grace: float = GRACE_S) -> None:
        self.rescue = rescue
        """Called from the watchdog's thread when the main thread is stuck."""
        self.grace = float(grace)
        self._claim = threading.Lock()  # whoever holds it ends the run
        self._settled = False
        self._fds: tuple[int, int] | None = None
        self._previous_fd = -1
        self._thread: threading.Thread | None = None

    def __enter__(self) -> Watchdog:
        if threading.current_thread() is not threading.main_thread():
            return self
        r, w = os.pipe()
        os.set_blocking(w, False)
        try:
            self._previous_fd = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
        except (ValueError, OSError):  # not possible here: no watchdog
            os.close(r)
            os.close(w)
            return self
        self._fds = (r, w)
        self._thread = threading.Thread(target=self._watch, name="hydrocosim-watchdog", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.settle()
        if self._fds is None:
            return
        r, w = self._fds
        self._fds = None
        with contextlib.suppress(ValueError, OSError):
            signal.set_wakeup_fd(self._previous_fd)
        os.close(w)  # the thread's read ends
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        with contextlib.suppress(OSError):
            os.close(r)

    def settle(self) -> None:
        """The main thread ends the run itself (the stepping stopped): from now on a signal is
        the main thread's. If the watchdog is already ending the run, wait for the exit."""
        if self._settled:
            return
        if not self._claim.acquire(blocking=False):
            threading.Event().wait()  # the watchdog writes the results and exits the process
        self._settled = True

    def _signals(self, data: bytes) -> list[int]:
        return [b for b in data if b in {int(s) for s in INTERRUPT_SIGNALS}]

    def _watch(self) -> None:
        assert self._fds is not None
        r = self._fds[0]
        while True:
            try:
                data = os.read(r, 64)
            except OSError:
                return
            if not data:  # the run ended: the pipe was closed
                return
            got = self._signals(data)
            if not got or self._settled:
                continue
            if self._wait_for_boundary(r, len(got)):
                continue
            if not self._claim.acquire(blocking=False):
                continue  # the main thread got there first
            self._end(got[0])

    def _wait_for_boundary(self, r: int, count: int) -> bool:
        """True if the main thread settles within the grace time; a second signal leaves it
        :data:`SECOND_GRACE_S` (a main thread in Python code gets it as KeyboardInterrupt)."""
        deadline = _monotonic() + (self.grace if count < 2 else SECOND_GRACE_S)
        while not self._settled:
            left = deadline - _monotonic()
            if left <= 0:
                return False
            ready, _, _ = select.select([r], [], [], min(left, 0.1))
            if ready:
                try:
                    data = os.read(r, 64)
                except OSError:
                    return True
                if not data:
                    return True
                more = len(self._signals(data))
                if more and count < 2:
                    deadline = min(deadline, _monotonic() + SECOND_GRACE_S)
                count += more
        return True

    def _end(self, signum: int) -> None:
        try:
            line = self.rescue(signum)
        except BaseException as exc:  # the process ends anyway; say why it ended like this
            line = f"interrupted by {signal_name(signum)}; writing the results failed: {exc}"
        with contextlib.suppress(OSError):
            sys.stderr.flush()
            os.write(2, (line.rstrip("\n") + "\n").encode("utf-8", "replace"))
        os._exit(1)


def _monotonic() -> float:
    import time

    return time.monotonic()


def busy_simulator(
    simulators: Mapping[str, Any], order: Sequence[str], time: float | None
) -> str | None:
    """The block whose FMU call the main thread is in, as far as the simulators tell: before
    the first communication point (``time`` None), the last one loaded (they are set up in
    turn); while stepping, the first in the stepping ``order`` whose last call began at
    ``time`` (those before it have moved on to the next point). ``None`` if neither tells."""
    if time is None:
        loaded = [n for n, s in simulators.items() if getattr(s, "_fmu", None) is not None]
        return loaded[-1] if loaded else None
    for name in order:
        at = getattr(simulators.get(name), "_time", None)
        if at is not None and at <= time:
            return str(name)
    return None


def abandon_files(sim: Any) -> None:
    """Remove the files a simulator's FMU was extracted to, without calling the FMU (the main
    thread may be inside it)."""
    from .fmu_library import remove_extracted

    folder = getattr(sim, "_unzipdir", None) or getattr(
        getattr(sim, "_entry", None), "unzipdir", None
    )
    if folder:
        with contextlib.suppress(OSError):
            remove_extracted(folder)
