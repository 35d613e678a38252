"""The log of an FMU instance, and the callbacks that deliver its messages through fmpy.

:class:`FMULog` keeps an instance's last messages, one line each, and marks where the current
FMU call began (so that a failure can quote what the FMU logged during it).

fmpy's logger proxy (``fmpy.logging.addLoggerProxy``, which formats the variadic FMI 2.0
message) keeps one callback for the whole process: the last one registered. Every FMI 2.0
FMU's messages therefore arrive at that one callback; :func:`fmi2_callbacks` tags each
instance's callbacks with a key passed as ``componentEnvironment`` and sends every message on
to the log that key belongs to. FMI 3.0 has no variadic logger and needs no proxy
(:func:`fmi3_logger`).
"""

from __future__ import annotations

import ctypes
import weakref
from collections import deque
from typing import Any

STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")
"""FMI status codes 0..5 by name."""

_LOG_TARGETS: weakref.WeakValueDictionary[int, FMULog] = weakref.WeakValueDictionary()
"""Logs by the key passed as ``componentEnvironment`` (see the module docstring)."""
_LOG_KEYS = iter(range(1, 1 << 62))
_PROXIED_LOGGER: list[object] = []
"""The callbacks whose Python logger fmpy's proxy calls (the last registered)."""


def status_name(status: int) -> str:
    """The FMI status ``status`` by name (``"error"``), or its number as text."""
    return STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else str(status)


class FMULog:
    """The last ``lines`` log messages of one FMU instance (``[STATUS] category: text``)."""

    def __init__(self, lines: int = 20) -> None:
        self.messages: deque[str] = deque(maxlen=lines)
        """The last messages, oldest first."""
        self.received = 0
        """Messages received so far."""
        self._mark = 0  # ... when the current FMU call began
        self.key = next(_LOG_KEYS)
        """This log's ``componentEnvironment`` key (FMI 2.0)."""

    def add(self, status: int, category: bytes | None, message: bytes | None) -> None:
        """Keep one message as one line (a pythonfmu exception report spans two)."""
        label = status_name(status).upper()
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        self.messages.append(" ".join(f"[{label}] {cat}: {text}".split()))
        self.received += 1

    def begin_call(self) -> None:
        """An FMU call begins: :meth:`call_messages` returns what it logs from here on."""
        self._mark = self.received

    def last(self) -> str | None:
        """The most recent message, if any."""
        return self.messages[-1] if self.messages else None

    def call_messages(self) -> list[str]:
        """The messages logged since :meth:`begin_call`."""
        n = min(self.received - self._mark, len(self.messages))
        return list(self.messages)[len(self.messages) - n :] if n > 0 else []


def fmi3_logger(log: FMULog) -> Any:
    """The FMI 3.0 ``logMessage`` callback writing into ``log``."""
    from fmpy.fmi3 import fmi3LogMessageCallback

    def log3(_env, status, category, message) -> None:
        log.add(status, category, message)

    return fmi3LogMessageCallback(log3)


def fmi2_callbacks(log: FMULog) -> Any:
    """FMI 2.0 ``fmi2CallbackFunctions`` whose logger writes into ``log``, routed through
    fmpy's logger proxy by ``log.key`` (see the module docstring). Keep the returned object
    alive as long as the instance."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    def log2(env, _instance, status, category, message) -> None:
        target = _LOG_TARGETS.get(env) if env else None
        (target or log).add(status, category, message)

    _LOG_TARGETS[log.key] = log
    callbacks = fmi2CallbackFunctions()
    callbacks.componentEnvironment = log.key
    callbacks.logger = fmi2CallbackLoggerTYPE(log2)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    try:
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(ctypes.byref(callbacks))
        # the proxy now calls this Python logger for every FMU: keep it alive until the next
        # one replaces it, even once this instance is gone
        _PROXIED_LOGGER[:] = [callbacks]
    except Exception:
        pass
    return callbacks
