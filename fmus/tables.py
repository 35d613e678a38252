"""The closure law and the load schedule as FMU parameters: fixed-size Real arrays with a count
(GovernorServo's ``closure_law_points``, ``closure_law_time``, ``closure_law_opening``;
LoadSchedule's ``change_count``, ``change_time``, ``change_value``, ``change_ramp``).

The one definition of their limits, for the scenario reader, the master, the SSP export and
both kinds of FMU: the array sizes :data:`LAW_POINTS` and :data:`LOAD_CHANGES` (``[limits]`` of
``parameters.toml``; the model descriptions state them as the counts' maxima and the arrays'
sizes; the native kernel's ``HC_LAW_MAX_POINTS`` and ``HC_LOAD_MAX_CHANGES`` are generated
from them, ``hc_limits.h``), the
element ranges in :mod:`.interface`, and what the elements say together (times increasing,
changes not overlapping) in :class:`~hydrocosim.fmus.physics.governor.ClosureLaw` and
:class:`~hydrocosim.fmus.physics.load_schedule.LoadTable`, whose messages the native FMUs repeat.
Free of pythonfmu and pythonfmu3; the physics is imported where a table is built (the
limits at import: ``parameters.py`` reads a TOML file, nothing more).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from .physics.parameters import limits

if TYPE_CHECKING:
    from .physics.governor import ClosureLaw
    from .physics.load_schedule import LoadTable

LAW_POINTS = limits().law_points
"""Size of the closure-law arrays (``[limits] law_points`` of ``parameters.toml``): the most
points a law may have in an FMU (a scenario with more is refused)."""
LOAD_CHANGES = limits().load_changes
"""Size of the load-schedule arrays (``[limits] load_changes``): the most changes a
LoadSchedule FMU takes."""
DEFAULT_LAW = ((0.0, 1.0), (4.0, 0.7), (20.0, 0.0))
"""GovernorServo's default closure law, (time [s], opening [pu]) points: the paper's case 1.1
(fast-slow two-stage closure in 20 s)."""


def array_parameters(name: str, values: Sequence[float]) -> dict[str, float]:
    """``{"name[1]": values[0], ...}``: the first elements of array parameter ``name``, as a
    master or an SSP parameter set gives them (the rest keep their start values)."""
    return {f"{name}[{i}]": float(x) for i, x in enumerate(values, start=1)}


def closure_law_parameters(law: ClosureLaw) -> dict[str, Any]:
    """GovernorServo's parameters of ``law``: ``closure_law_points`` and its points' times and
    openings (a law has at most :data:`LAW_POINTS` points: ``ClosureLaw`` refuses more)."""
    return {
        "closure_law_points": len(law.times),
        **array_parameters("closure_law_time", law.times),
        **array_parameters("closure_law_opening", law.openings),
    }


def closure_law_of(points: int, times: Sequence[float], openings: Sequence[float]) -> ClosureLaw:
    """The closure law of GovernorServo's parameters: the first ``points`` times and openings
    (``ValueError`` with the law's own message when they do not make one)."""
    from .physics.governor import ClosureLaw

    return ClosureLaw(tuple(times[:points]), tuple(openings[:points]))


def load_table_parameters(table: LoadTable) -> dict[str, Any]:
    """LoadSchedule's parameters of ``table`` (at most :data:`LOAD_CHANGES` changes:
    ``LoadTable`` refuses more)."""
    changes = table.changes
    return {
        "initial": float(table.initial),
        "change_count": len(changes),
        **array_parameters("change_time", [c.time for c in changes]),
        **array_parameters("change_value", [c.value for c in changes]),
        **array_parameters("change_ramp", [c.ramp for c in changes]),
    }


def load_table_of(
    initial: float,
    count: int,
    times: Sequence[float],
    values: Sequence[float],
    ramps: Sequence[float],
) -> LoadTable:
    """The load table of LoadSchedule's parameters: ``initial`` and the first ``count``
    changes (``ValueError`` with the table's own message when they do not make one)."""
    from .physics.load_schedule import LoadChange, LoadTable

    changes = zip(times[:count], values[:count], ramps[:count], strict=True)
    return LoadTable(float(initial), tuple(LoadChange(t, v, r) for t, v, r in changes))
