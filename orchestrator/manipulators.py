"""Manipulators: master-driven inputs (libcosim's *manipulator* role).

A manipulator writes scenario values into the bound input buffers of simulators at a given
time, before the coupling algorithm sends the inputs. The one used here is the load torque
schedule m_g(t) (deviation) or M_g(t) (per-unit) [pu] applied to ``Shafting.load_torque``.
"""

from __future__ import annotations

import bisect
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .connections import LOAD_TORQUE_INPUT, VariableRef
from .simulators import Simulator


@dataclass(frozen=True)
class LoadChange:
    """One change of the load torque."""

    time: float
    """Time the change starts [s]."""
    value: float
    """Load torque after the change [pu]."""
    ramp: float = 0.0
    """Duration of a linear ramp to ``value`` [s]; 0 is a step at ``time``."""


class LoadSchedule:
    """Piecewise load torque: ``initial`` until the first change, then steps or linear ramps.

    A step at ``time`` takes effect at ``time`` itself (right-continuous): the step that starts
    at a change time already sees the new value. Changes must be in time order and must not
    overlap (each starts after the previous ramp has ended).
    """

    def __init__(self, initial: float, changes: Sequence[LoadChange] = ()) -> None:
        self.initial = float(initial)
        """Load torque before the first change [pu]."""
        self.changes = tuple(changes)
        """The changes, in time order."""
        end = float("-inf")
        for c in self.changes:
            if c.ramp < 0.0:
                raise ValueError(f"load change at t = {c.time} s has a negative ramp {c.ramp}")
            if c.time < end:
                raise ValueError(f"load change at t = {c.time} s starts before the previous "
                                 f"one has ended (t = {end} s)")
            end = c.time + c.ramp
        self._times = [c.time for c in self.changes]

    def value(self, time: float) -> float:
        """Load torque at ``time`` [pu]."""
        i = bisect.bisect_right(self._times, time)  # changes with c.time <= time
        if i == 0:
            return self.initial
        c = self.changes[i - 1]
        before = self.changes[i - 2].value if i >= 2 else self.initial
        if c.ramp > 0.0 and time < c.time + c.ramp:
            return before + (c.value - before) * (time - c.time) / c.ramp
        return c.value

    def jumps_in(self, start: float, stop: float) -> bool:
        """True if the load steps (a change with no ramp) at a time in (start, stop] [s]."""
        return any(start < c.time <= stop and c.ramp == 0.0 for c in self.changes)

    def first_change_time(self) -> float | None:
        """Time of the first change [s], or ``None`` if the load is constant."""
        return self.changes[0].time if self.changes else None


class Manipulator(ABC):
    """Writes master-driven values into simulator input buffers."""

    @property
    @abstractmethod
    def targets(self) -> list[VariableRef]:
        """The inputs this manipulator drives (bound by the execution before :meth:`bind`)."""

    @abstractmethod
    def bind(self, simulators: Mapping[str, Simulator]) -> None:
        """Resolve the targets to buffer positions."""

    @abstractmethod
    def apply(self, time: float) -> None:
        """Write the values at ``time`` [s] into the bound input buffers."""

    def jumps_in(self, start: float, stop: float) -> bool:
        """True if a driven value is discontinuous at a time in (start, stop] [s]: the
        coupling then restarts its input extrapolation (a slope across a jump is wrong)."""
        return False


class LoadTorqueManipulator(Manipulator):
    """Drives ``Shafting.load_torque`` from a :class:`LoadSchedule`."""

    def __init__(self, schedule: LoadSchedule, target: VariableRef | None = None) -> None:
        self.schedule = schedule
        """The load torque schedule."""
        self._target = target or VariableRef(*LOAD_TORQUE_INPUT)
        self._buffer = None
        self._index = -1

    @property
    def targets(self) -> list[VariableRef]:
        return [self._target]

    def bind(self, simulators: Mapping[str, Simulator]) -> None:
        sim = simulators[self._target.block]
        self._buffer = sim.inputs
        self._index = sim.input_index(self._target.variable)

    def apply(self, time: float) -> None:
        self._buffer[self._index] = self.schedule.value(time)

    def jumps_in(self, start: float, stop: float) -> bool:
        return self.schedule.jumps_in(start, stop)
