"""The long phases of a command, announced to whoever listens: building FMUs, the monolithic
reference solve, the shaft's critical speeds, writing plots.

The code that does the work opens a phase (:func:`phase`) and may report how far it got
(:meth:`Phase.advance`, a fraction in [0, 1]); a listener installed with :func:`listening`
receives every :class:`PhaseEvent` (the command line prints them on stderr; the API, by
default, has no listener and says nothing). The listener is a context variable: a thread or a
study worker without one is silent.

Phase names (:data:`BUILD_FMUS`, ...) are stable; the ``detail`` text is for people.
"""

from __future__ import annotations

import contextlib
import contextvars
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Literal

BUILD_FMUS = "build-fmus"
"""Building FMUs from the sources (pythonfmu or native, on first use or after a change)."""
REFERENCE = "reference"
"""The monolithic reference solve (``hydrocosim steps``, ``run --monolithic``)."""
CRITICAL_SPEEDS = "critical-speeds"
"""The shaft's critical speeds of a parameter set not computed before (cached on disk)."""
PLOTS = "plots"
"""Writing the PNG plots of a run, a suite or a study."""


@dataclass(frozen=True)
class PhaseEvent:
    """One moment of a phase."""

    name: str
    """The phase (:data:`BUILD_FMUS`, :data:`REFERENCE`, ...)."""
    detail: str
    """What is done, for people (``"native FMUs, FMI 2.0"``)."""
    state: Literal["start", "progress", "end"]
    """Started, advanced, or ended (also on failure: ``ok`` False)."""
    fraction: float | None = None
    """How far it got, in [0, 1], if the phase knows."""
    elapsed: float | None = None
    """Seconds since the start (``progress`` and ``end``)."""
    ok: bool = True
    """False for the end of a phase that raised."""


Listener = Callable[[PhaseEvent], None]
"""Receives the events of every phase."""

_LISTENER: contextvars.ContextVar[Listener | None] = contextvars.ContextVar(
    "hydrocosim_phase_listener", default=None
)


@contextlib.contextmanager
def listening(listener: Listener | None) -> Iterator[None]:
    """Send the events of the phases opened inside to ``listener`` (``None``: to nobody)."""
    token = _LISTENER.set(listener)
    try:
        yield
    finally:
        _LISTENER.reset(token)


class Phase:
    """An open phase: :meth:`advance` reports progress."""

    def __init__(self, name: str, detail: str, listener: Listener | None) -> None:
        self.name, self.detail = name, detail
        self._listener = listener
        self._start = time.perf_counter()
        self._last = -1.0

    def _send(self, state: Literal["start", "progress", "end"], **kw: object) -> None:
        if self._listener is not None:
            elapsed = None if state == "start" else time.perf_counter() - self._start
            self._listener(PhaseEvent(self.name, self.detail, state, elapsed=elapsed, **kw))  # type: ignore[arg-type]

    def advance(self, fraction: float) -> None:
        """Report ``fraction`` in [0, 1] done (sent when it moved by at least 1 %)."""
        fraction = min(max(float(fraction), 0.0), 1.0)
        if self._listener is not None and fraction - self._last >= 0.01:
            self._last = fraction
            self._send("progress", fraction=fraction)


@contextlib.contextmanager
def phase(name: str, detail: str = "") -> Iterator[Phase]:
    """Announce a phase to the current listener: ``start`` now, ``end`` when the block
    leaves (``ok`` False if it raised)."""
    p = Phase(name, detail, _LISTENER.get())
    p._send("start")
    try:
        yield p
    except BaseException:
        p._send("end", ok=False)
        raise
    p._send("end", fraction=1.0)
