"""Load torque schedule m_g(t) (deviation) or M_g(t) (per-unit) as a table, for the LoadSchedule
FMU that carries a scenario's load changes into other co-simulation tools (docs/interop.md).

The semantics are those of the master's manipulator (``hydrocosim.unit.loads.LoadSchedule``):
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

from .parameters import limits
from .text_fields import parse_number, split_fields, strip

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
        object.__setattr__(self, "changes", tuple(self.changes))
        if len(self.changes) > (n := limits().load_changes):
            raise ValueError(f"the load schedule has more than {n} changes")
        end = -math.inf
        for c in self.changes:
            if not (math.isfinite(c.time) and math.isfinite(c.value) and c.ramp >= 0.0):
                raise ValueError(f"load change {c} needs a finite time and value and ramp >= 0")
            if c.time < end:
                raise ValueError(
                    f"load change at t = {c.time} s starts before the previous one "
                    f"has ended (t = {end} s)"
                )
            end = c.time + c.ramp

    @classmethod
    def parse(cls, initial: float, text: str) -> LoadTable:
        """Table from the FMU string form ``"time value [ramp]; ..."`` (ramp defaults to 0),
        read as the native FMU reads it (:mod:`.text_fields`)."""
        changes: list[LoadChange] = []
        for item in text.split(";"):
            parts = split_fields(item)
            if not parts:
                continue
            if len(parts) not in (2, 3):
                raise ValueError(f"load change {strip(item)!r} is not 'time value [ramp]'")
            values = [parse_number(p, "load schedule") for p in parts]
            if len(changes) == (n := limits().load_changes):
                raise ValueError(f"the load schedule has more than {n} changes")
            changes.append(LoadChange(*values))
        return cls(float(initial), tuple(changes))

    def to_text(self) -> str:
        """The FMU string form (round-trips with :meth:`parse`)."""
        return "; ".join(f"{c.time!r} {c.value!r} {c.ramp!r}" for c in self.changes)

    def jumps_in(self, start: float, stop: float) -> bool:
        """True if the load steps (a change with no ramp) at a time in (start, stop] [s]."""
        return any(start < c.time <= stop and c.ramp == 0.0 for c in self.changes)

    def first_change_time(self) -> float | None:
        """Time of the first change [s], or ``None`` if the load is constant."""
        return self.changes[0].time if self.changes else None

    def breakpoints(self) -> list[float]:
        """Times where the load is not smooth: step times, ramp starts and ends [s]."""
        return sorted({t for c in self.changes for t in (c.time, c.time + c.ramp)})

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
