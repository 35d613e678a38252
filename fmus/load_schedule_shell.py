"""Shell core of the LoadSchedule FMU (the load torque source of SSP packages,
docs/interop.md), a sibling of :mod:`.shells`: the variables of :mod:`.interface` (``initial``,
``change_count``, ``change_time``, ``change_value``, ``change_ramp``, output ``load_torque``)
over :class:`~hydrocosim.fmus.physics.load_schedule.LoadTable`.

The table is built on first use after a parameter changed (parameters may be set before or
during initialisation mode): changes that do not make a table (out of order, overlapping)
fail leaving initialisation mode, or reading the output while in it. The native LoadSchedule
(``fmus/native/c/load_schedule.c``) does the same. Light on purpose: it imports neither numpy
nor the block models.
"""

from __future__ import annotations

from .physics.load_schedule import LoadTable
from .shells import check_step, finite_start
from .tables import load_table_of

NAME = "LoadSchedule"


class LoadScheduleCore:
    """Load (generator) torque schedule: initial value, then steps or linear ramps."""

    # the shell's variables (registered from :mod:`.interface`; annotations for the type
    # checker only, as in :class:`~hydrocosim.fmus.shells._Core`)
    initial: float
    change_count: int
    change_time: list[float]
    change_value: list[float]
    change_ramp: list[float]
    _time = 0.0
    _key: tuple | None = None
    _table = LoadTable()

    def setup_core(self) -> None:
        """Nothing to build before the parameters are known (call at the end of
        ``__init__``, as the other cores)."""
        self._time = 0.0
        self._key = None

    def _current_table(self) -> LoadTable:
        arrays = (self.change_time, self.change_value, self.change_ramp)
        key = (self.initial, self.change_count, *(tuple(a) for a in arrays))
        if key != self._key:
            self._table = load_table_of(self.initial, self.change_count, *arrays)
            self._key = key
        return self._table

    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        self._time = finite_start(start_time)

    def exit_initialization_mode(self) -> None:
        self._current_table()  # changes that make no table fail here (fmi2Error)

    @property
    def load_torque(self) -> float:
        return self._current_table().value(self._time)

    def do_step(self, current_time: float, step_size: float) -> bool:
        check_step("LoadSchedule", current_time, step_size)
        self._time = current_time + step_size
        return True
