"""Manipulators: master-driven inputs (libcosim's *manipulator* role).

A manipulator writes values into the bound input buffers of simulators at a given time, before
the coupling algorithm sends the inputs. :class:`ScheduleManipulator` drives one input from any
time schedule (an object with ``value(t)`` and ``jumps_in(start, stop)``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Protocol

import numpy as np

from .connections import VariableRef
from .simulator import Simulator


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


class Schedule(Protocol):
    """A scalar function of time with known discontinuities."""

    def value(self, time: float) -> float:
        """The value at ``time`` [s]."""
        ...

    def jumps_in(self, start: float, stop: float) -> bool:
        """True if the value jumps at a time in (start, stop] [s]."""
        ...


class ScheduleManipulator(Manipulator):
    """Drives one real input from a :class:`Schedule`."""

    def __init__(self, target: VariableRef, schedule: Schedule) -> None:
        self.schedule = schedule
        """The driving schedule."""
        self._target = target
        self._buffer: np.ndarray = np.zeros(0)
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
