"""Stop conditions: end a run cleanly when its question has been answered.

A stop condition is any object with ``bind(simulators)`` and ``check(time) -> reason | None``
(:class:`StopCondition`); the execution checks each at every communication point and ends the
run, complete, with the first reason given. :class:`ThresholdStop` watches one output.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

from .simulator import Simulator


class StopCondition(Protocol):
    """What the execution needs of a stop condition."""

    def bind(self, simulators: Mapping[str, Simulator]) -> None:
        """Resolve what it watches (called once, after the simulators are bound)."""
        ...

    def check(self, time: float) -> str | None:
        """The reason to stop at communication point ``time`` [s], or ``None`` to go on."""
        ...


class ThresholdStop:
    """Stops at the first communication point where an output is at or below (or, with
    ``below=False``, at or above) ``threshold``."""

    def __init__(
        self,
        block: str,
        variable: str,
        threshold: float,
        *,
        below: bool = True,
        reason: str = "{ref} = {value:.3g} reached {threshold:g}",
    ) -> None:
        self.block, self.variable = block, variable
        self.threshold = float(threshold)
        self.below = below
        self.reason = reason
        """Message template: ``{ref}``, ``{value}``, ``{threshold}`` and ``{time}`` [s]."""
        self._sim: Simulator | None = None
        self._index = -1

    def bind(self, simulators: Mapping[str, Simulator]) -> None:
        """Resolve the watched output (it must be a bound output of the block)."""
        self._sim = simulators[self.block]
        self._index = self._sim.output_index(self.variable)

    def check(self, time: float) -> str | None:
        assert self._sim is not None
        value = float(self._sim.outputs[self._index])
        hit = value <= self.threshold if self.below else value >= self.threshold
        if not hit:
            return None
        return self.reason.format(
            ref=f"{self.block}.{self.variable}", value=value, threshold=self.threshold, time=time
        )
