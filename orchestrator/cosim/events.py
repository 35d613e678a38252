"""Known events of a run, for error-controlled steps: times where an input jumps or kinks, and
levels an output crosses where a block switches its equations.

The caller hands them over as data (the generic master does not know what they mean):

* event **times** (:class:`EventTimes`): a communication point is put on each, and the
  extrapolation of the inputs restarts there (a slope across a jump or a kink is wrong);
* **crossings** (:class:`Crossing`): an output passing a level between two communication
  points makes the master repeat the step, shortened to end where the output reaches the level
  (the secant of its values at the step's two ends), until the crossing lies at a step's end to
  within :data:`CROSSING_TOLERANCE` of the step. The point is then treated as an event time.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import ModelError
from .connections import VariableRef
from .simulator import Simulator

CROSSING_TOLERANCE = 1e-3
"""A crossing is hit when it lies this close to a step's end, as a fraction of the step."""
MAX_CROSSING_TRIALS = 6
"""Most repetitions of one step to put a communication point on a crossing."""


@dataclass(frozen=True)
class Crossing:
    """An output of a block crossing ``level``, in either direction."""

    ref: VariableRef
    """The output, ``Block.variable``."""
    level: float
    """The level, in the output's unit."""


class EventTimes:
    """Sorted event times inside (start, stop) [s]."""

    def __init__(self, times: Iterable[float], start: float, stop: float) -> None:
        inside = {float(t) for t in times if math.isfinite(t) and start < t < stop}
        self.times = sorted(inside)
        """The event times, increasing."""

    def next_after(self, time: float) -> float | None:
        """The first event time after ``time`` (by more than a rounding error), if any."""
        i = bisect.bisect_right(self.times, time + 1e-12 * max(1.0, abs(time)))
        return self.times[i] if i < len(self.times) else None

    def at(self, time: float) -> bool:
        """True if ``time`` is an event time (to a rounding error)."""
        i = bisect.bisect_left(self.times, time - 1e-12 * max(1.0, abs(time)))
        return i < len(self.times) and abs(self.times[i] - time) <= 1e-12 * max(1.0, abs(time))


class CrossingWatch:
    """The crossings' outputs at the last accepted communication point, and where a step
    crossed one."""

    def __init__(self, crossings: Sequence[Crossing], simulators: Mapping[str, Simulator]) -> None:
        self._watched: list[tuple[Any, int, float]] = []
        for c in crossings:
            sim = simulators.get(c.ref.block)
            if sim is None or c.ref.variable not in sim.output_names:
                raise ModelError(
                    f"cannot watch {c.ref} for a crossing: not a bound output of a block "
                    f"({', '.join(simulators)})"
                )
            self._watched.append((sim.output_values, sim.output_index(c.ref.variable), c.level))
        self._before = [0.0] * len(self._watched)

    def keep(self) -> None:
        """Remember the watched outputs now (an accepted communication point)."""
        self._before = [values[i] for values, i, _ in self._watched]

    def first_crossing(self) -> float | None:
        """The earliest crossing in the last step, as a fraction of it in (0, 1]: by the
        secant of each output's values at the step's ends; ``None`` without one."""
        first = None
        for (values, i, level), a in zip(self._watched, self._before, strict=True):
            b = values[i]
            da, db = a - level, b - level
            if da == 0.0:
                continue  # on the level at the start: located by the step before
            if db == 0.0:
                fraction = 1.0
            elif (da < 0.0) != (db < 0.0):
                fraction = da / (da - db)
            else:
                continue
            if first is None or fraction < first:
                first = fraction
        return first
