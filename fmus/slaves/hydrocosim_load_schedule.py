"""FMU shell of the load torque schedule: a source block that outputs m_g(t) (or M_g(t)) for
``Shafting.load_torque`` in tools without the master's manipulator (docs/interop.md). It
registers the variables of :mod:`hydrocosim.fmus.interface` and leaves the rest to
:class:`~hydrocosim.fmus.load_schedule_shell.LoadScheduleCore`, over
:class:`hydrocosim.fmus.physics.load_schedule.LoadTable`. The native LoadSchedule
(``fmus/native``) has the same interface and behaviour."""

from __future__ import annotations

from hydrocosim.fmus.fmi2_units import Fmi2SlaveWithUnits
from hydrocosim.fmus.interface import AUTHOR, DESCRIPTIONS, MODEL_VERSION
from hydrocosim.fmus.load_schedule_shell import LoadScheduleCore
from hydrocosim.fmus.slave_support import register_interface


class LoadSchedule(LoadScheduleCore, Fmi2SlaveWithUnits):
    """Load (generator) torque schedule: initial value, then steps or linear ramps."""

    description = DESCRIPTIONS["LoadSchedule"]
    author = AUTHOR
    version = MODEL_VERSION

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_interface(self, "LoadSchedule")
        self.setup_core()
