"""Stop conditions: end a run cleanly when the scenario's question has been answered.

The one used here ends a load rejection when the unit has come to rest: the surface-cluster
torque of Eq. 28 and the oil film (sigma ~ omega) are written for forward rotation, so past
standstill the model has left its range (the orbit then grows until the seal clearance).
"""

from __future__ import annotations

from collections.abc import Mapping

from .simulators import Simulator


class StandstillStop:
    """Stops the run at the first communication point where ``Shafting.omega <= 0``."""

    def __init__(self, block: str = "Shafting", variable: str = "omega") -> None:
        self.block, self.variable = block, variable
        self._sim: Simulator | None = None
        self._index = -1

    def bind(self, simulators: Mapping[str, Simulator]) -> None:
        """Resolve the watched output (it must be a bound output of the block)."""
        self._sim = simulators[self.block]
        self._index = self._sim.output_index(self.variable)

    def check(self, time: float) -> str | None:
        """The reason to stop at ``time`` [s], or ``None`` to go on."""
        assert self._sim is not None
        omega = float(self._sim.outputs[self._index])
        if omega <= 0.0:
            return (
                f"unit at standstill ({self.block}.{self.variable} = {omega:.3g} rad/s) "
                f"at t = {time:.6g} s"
            )
        return None
