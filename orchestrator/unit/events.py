"""The unit's known events, handed to the generic master as data for adaptive steps
(docs/coupling.md, Events): the times where an input jumps or kinks, and the output levels
where a block switches its equations.

* **Load changes**: a step, or the start and end of a ramp, of the load torque
  (:meth:`~hydrocosim.fmus.physics.load_schedule.LoadTable.breakpoints`).
* **Closure-law kinks**: the law's points, where the opening's slope jumps (law mode).
* **Turbine region switches**: the opening crossing a limit of Eq. 2 (``y_b1``, ``y_b2``: the
  paper's 0.6, 0.85), where the turbine's opening coefficient c(y) changes (docs/model.md,
  Region switches): a crossing of ``GovernorServo.opening``.
* **Standstill** (``stop_at_standstill``): ``Shafting.omega`` crossing 0, where the run stops.

The monolithic reference stops its integration at the same events
(:class:`hydrocosim.fmus.physics.coupled.CoupledSystem`).
"""

from __future__ import annotations

from ..cosim.connections import VariableRef
from ..cosim.events import Crossing
from .interface import GOVERNOR_SERVO, SHAFTING
from .scenario import Scenario


def event_times(scenario: Scenario) -> list[float]:
    """Load-change and closure-law times [s] of the scenario, increasing."""
    times = set(scenario.load.schedule().breakpoints())
    if scenario.is_closure_law:
        times.update(scenario.governor.closure_law().times)
    return sorted(times)


def crossings(scenario: Scenario) -> list[Crossing]:
    """The opening at each region limit of the scenario's turbine (``y_b1``, ``y_b2``), and
    the shaft's standstill when the scenario stops there."""
    runner = scenario.runner()
    limits = (runner.y_b1, runner.y_b2)
    out = [Crossing(VariableRef(GOVERNOR_SERVO, "opening"), limit) for limit in limits]
    if scenario.stops_at_standstill:
        out.append(Crossing(VariableRef(SHAFTING, "omega"), 0.0))
    return out
