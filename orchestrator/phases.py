"""Long phases announced as they start: building FMUs, the monolithic reference solve, writing
the plots and the report. The layer that starts a phase says so with :func:`announce`; whoever
listens (the command line, :func:`listening`) shows it, so that nothing runs silently for
seconds. Without a listener an announcement costs nothing; worker processes have none.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

PhaseListener = Callable[[str, dict[str, Any]], None]
"""Called as ``listener(phase, detail)``; ``phase`` is one of :data:`PHASES`."""

PHASES = ("build", "reference", "plots")
"""``build``: FMUs built from the sources (``kind``, ``fmi``, ``folder``); ``reference``: the
monolithic reference solved (``end_time``); ``plots``: the plots and report written
(``folder``)."""

_LISTENERS: list[PhaseListener] = []


def announce(phase: str, **detail: Any) -> None:
    """Tell every listener that ``phase`` starts now."""
    for listener in list(_LISTENERS):
        listener(phase, detail)


@contextlib.contextmanager
def listening(listener: PhaseListener) -> Iterator[None]:
    """Call ``listener`` for every phase announced within the block."""
    _LISTENERS.append(listener)
    try:
        yield
    finally:
        _LISTENERS.remove(listener)
