"""SIGINT, SIGTERM and SIGHUP: one way to end a run, whichever of the three arrives.

A terminal's Ctrl-C (SIGINT), a ``kill`` or a service manager (SIGTERM) and a closed terminal
or ssh session (SIGHUP) all end a run the same way: the stepping stops between two
communication steps, the results computed so far are written, marked incomplete, the FMUs'
temporary folders are removed, and the command exits with status 1.

* :func:`deferred_interrupts` — while active (in the main thread), the first of these signals
  only sets a flag that the caller checks at safe points (between steps, after a set of files
  is in place); the handlers are then put back, so that a second signal acts at once.
* :func:`interrupts_raise` — SIGTERM and SIGHUP raise :class:`KeyboardInterrupt`, as Python's
  default SIGINT handler does, so that ``finally`` blocks and context managers clean up (the
  command line installs it for the whole command).

A signal that is ignored when the run starts (``nohup`` ignores SIGHUP, a background job may
ignore SIGINT) stays ignored. Outside the main thread (a worker thread of a study) signal
handlers cannot be installed: both context managers then do nothing.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType
from typing import Any

INTERRUPT_SIGNALS: tuple[signal.Signals, ...] = tuple(
    s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None
)
"""The signals that end a run like Ctrl-C (SIGHUP where the platform has it)."""


def signal_name(signum: int | None) -> str:
    """``SIGTERM`` for 15, ... (``"signal N"`` for an unknown number)."""
    if signum is None:
        return "interrupt"
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


class Pending:
    """The first interrupt signal received while deferred (``None``: none)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        """The signal's number, once one arrived."""

    def __bool__(self) -> bool:
        return self.signum is not None

    def __getitem__(self, index: int) -> bool:
        # ``flag[0]``: the list-of-one-flag interface of the earlier SIGINT-only helper
        if index != 0:
            raise IndexError(index)
        return self.signum is not None

    def reraise(self) -> None:
        """Deliver the deferred signal now, to whatever handler is installed (the default
        SIGINT handler raises KeyboardInterrupt; the command line's SIGTERM/SIGHUP handlers do
        too)."""
        if self.signum is not None:
            signum, self.signum = self.signum, None
            signal.raise_signal(signum)


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[Pending]:
    """Defer SIGINT, SIGTERM and SIGHUP: the first one sets :attr:`Pending.signum` and puts
    the previous handlers back (a second signal acts at once); on exit the previous handlers
    are restored. The caller decides what a pending signal means (see the module docstring)."""
    pending = Pending()
    if not _in_main_thread():
        yield pending
        return
    previous: dict[int, Any] = {}

    def restore() -> None:
        for signum, handler in previous.items():
            with contextlib.suppress(ValueError, OSError):
                signal.signal(signum, handler)

    def handler(signum: int, frame: FrameType | None) -> None:
        if pending.signum is None:
            pending.signum = signum
        restore()

    for signum in INTERRUPT_SIGNALS:
        current = signal.getsignal(signum)
        if current is signal.SIG_IGN:  # nohup, or a background job: ignored stays ignored
            continue
        previous[signum] = signal.SIG_DFL if current is None else current
        signal.signal(signum, handler)
    try:
        yield pending
    finally:
        restore()


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt(signal_name(signum))


@contextlib.contextmanager
def interrupts_raise() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`KeyboardInterrupt` (as SIGINT does by default) while
    active, in the main thread; the previous handlers are restored on exit."""
    if not _in_main_thread():
        yield
        return
    previous: dict[int, Any] = {}
    for signum in INTERRUPT_SIGNALS:
        current = signal.getsignal(signum)
        if signum == signal.SIGINT or current is signal.SIG_IGN:
            continue
        previous[signum] = current
        signal.signal(signum, _raise_interrupt)
    try:
        yield
    finally:
        for number, handler in previous.items():
            with contextlib.suppress(ValueError, OSError, TypeError):
                signal.signal(number, signal.SIG_DFL if handler is None else handler)
