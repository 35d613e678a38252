"""Manipulators: master-driven inputs (libcosim's *manipulator* role).

A manipulator writes scenario values into the bound input buffers of simulators at a given
time, before the coupling algorithm sends the inputs. The one used here is the load torque
schedule m_g(t) (deviation) or M_g(t) (per-unit) [pu] applied to ``Shafting.load_torque``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping

from fmus.physics.load_schedule import LoadChange, LoadTable

__all__ = ["LoadChange", "LoadSchedule", "LoadTorqueManipulator", "Manipulator"]

from .connections import LOAD_TORQUE_INPUT, VariableRef
from .simulators import Simulator

# One load-schedule implementation for the master and the LoadSchedule FMU of SSP exports.
LoadSchedule = LoadTable
"""The load torque schedule (:class:`fmus.physics.load_schedule.LoadTable`)."""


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
