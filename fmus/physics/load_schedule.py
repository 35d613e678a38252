"""Load torque schedule m_g(t) (deviation) or M_g(t) (per-unit) as a table, for the LoadSchedule
FMU that carries a scenario's load changes into other co-simulation tools (docs/interop.md).

The semantics are those of the master's manipulator (``orchestrator.manipulators.LoadSchedule``):
``initial`` until the first change; a change at ``time`` steps (``ramp`` = 0) or ramps linearly
over ``[time, time + ramp]`` to ``value``; right-continuous, so the step that starts at a change
time already sees the new value. Tools that accumulate time as ``t += dt`` reach 20 s as
19.999999999999996 s; a change is therefore taken at ``t >= time - tolerance`` with a tolerance
of 1e-9·max(1, |t|) s, far below any communication step.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

TIME_TOLERANCE = 1e-9
"""Relative time tolerance [s per s, at least 1e-9 s] for reaching a change time."""


@dataclass(frozen=True)
class LoadChange:
    """One change of the load torque."""

    time: float
    """Start of the change [s]."""
    value: float
    """Load torque after the change [pu]."""
    ramp: float = 0.0
    """Duration of the linear ramp [s]; 0 is a step."""


@dataclass(frozen=True)
class LoadTable:
    """Piecewise load torque: ``initial``, then steps or ramps in time order."""

    initial: float = 0.0
    """Load torque before the first change [pu]."""
    changes: tuple[LoadChange, ...] = ()
    """Changes in time order, none starting before the previous ramp ended."""

    def __post_init__(self) -> None:
        end = -math.inf
        for c in self.changes:
            if not (math.isfinite(c.time) and math.isfinite(c.value) and c.ramp >= 0.0):
                raise ValueError(f"load change {c} needs a finite time and value and ramp >= 0")
            if c.time < end:
                raise ValueError(f"load change at t = {c.time} s starts before the previous one "
                                 f"has ended (t = {end} s)")
            end = c.time + c.ramp

    @classmethod
    def parse(cls, initial: float, text: str) -> LoadTable:
        """Table from the FMU string form ``"time value [ramp]; ..."`` (ramp defaults to 0)."""
        changes = []
        for item in text.split(";"):
            parts = item.replace(",", " ").split()
            if not parts:
                continue
            if len(parts) not in (2, 3):
                raise ValueError(f"load change {item.strip()!r} is not 'time value [ramp]'")
            changes.append(LoadChange(*(float(p) for p in parts)))
        return cls(float(initial), tuple(changes))

    def to_text(self) -> str:
        """The FMU string form (round-trips with :meth:`parse`)."""
        return "; ".join(f"{c.time!r} {c.value!r} {c.ramp!r}" for c in self.changes)

    def value(self, time: float) -> float:
        """Load torque at ``time`` [pu]."""
        times = [c.time for c in self.changes]
        reached = time + TIME_TOLERANCE * max(1.0, abs(time))
        i = bisect.bisect_right(times, reached)
        if i == 0:
            return self.initial
        c = self.changes[i - 1]
        before = self.changes[i - 2].value if i >= 2 else self.initial
        if c.ramp > 0.0 and time < c.time + c.ramp:
            return before + (c.value - before) * max(0.0, time - c.time) / c.ramp
        return c.value
