"""What an SSP package describes (:class:`SspSystem` of :class:`SspComponent`), the
connectors of a component and the LoadSchedule component of a scenario's load changes: the
parts a unit's package (:mod:`.ssp`) and a plant's (:mod:`.plant_ssp`) are made of."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydrocosim.fmus.tables import load_table_parameters

from ..cosim.connections import Connection
from ..cosim.model import ModelInfo
from ..cosim.simulator import ParameterValue
from ..unit.scenario import LoadConfig, Scenario

LOAD_SCHEDULE = "LoadSchedule"
"""Component name of the load torque source in packages with load changes."""


@dataclass
class SspComponent:
    """One component (FMU) of the system."""

    name: str
    """Instance name, e.g. ``Shafting``."""
    source: str
    """FMU path inside the package, e.g. ``resources/Shafting.fmu``."""
    parameters: dict[str, ParameterValue] = field(default_factory=dict)
    """Values set before initialisation (parameters and start values of unconnected inputs)."""
    connectors: list[tuple[str, str, str | None]] = field(default_factory=list)
    """(name, kind, unit) of the connected inputs and of every real output."""
    origins: dict[str, str] = field(default_factory=dict)
    """Where each parameter value was read (the ``.ssv`` member), for messages."""


@dataclass
class SspSystem:
    """What an SSP package describes: components, connections and the experiment."""

    name: str
    """System name."""
    components: dict[str, SspComponent]
    """Components by name."""
    connections: list[Connection]
    """Output → input connections."""
    start: float = 0.0
    """Start time [s]."""
    stop: float | None = None
    """Stop time [s]."""
    step: float | None = None
    """Communication step [s] (OSP ``FixedStepAlgorithm`` ``baseStepSize``)."""
    scenario: dict[str, Any] | None = None
    """The hydrocosim scenario (validated model dump), if the package was exported by it."""
    coupling: dict[str, Any] | None = None
    """The coupling the package was made for (hydrocosim annotation): ``scheme``, ``order``
    (component names) and ``extrapolation``; a hydrocosim master runs it so."""
    master_inputs: list[tuple[str, str]] = field(default_factory=list)
    """(component, input): a schedule component whose output a hydrocosim master applies as a
    master-driven input (evaluated at any time, its jumps known), as the scenario run does."""
    system_name: str = "System"
    """Name of the ``ssd:System`` element."""
    description: str = ""
    """Description of the ``ssd:System`` element."""
    units: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Definitions of connector units other than those of the hydrocosim FMUs: unit name ->
    SI base-unit exponents and ``factor``, e.g. ``{"N": {"kg": 1, "m": 1, "s": -2}}``."""

    def order(self) -> list[str]:
        """The components in file order (the master's transfer order among components whose
        FMUs' declared dependencies leave them free, :func:`~hydrocosim.cosim.transfer_order`)."""
        return list(self.components)


def component_connectors(
    name: str, model: ModelInfo, connected: set[tuple[str, str]]
) -> list[tuple[str, str, str | None]]:
    """(name, kind, unit) of a component's connectors: every real output and the real inputs
    that are connected (``connected``: (component, input) pairs)."""
    return [
        (v.name, v.causality, v.unit)
        for v in model.variables.values()
        if v.is_real
        and (v.causality == "output" or (v.causality == "input" and (name, v.name) in connected))
    ]


def load_schedule_parameters(load: LoadConfig) -> dict[str, ParameterValue]:
    """The LoadSchedule component's parameters for a scenario's ``[load]``."""
    from hydrocosim.fmus.physics.load_schedule import LoadChange, LoadTable

    table = LoadTable(
        load.initial, tuple(LoadChange(c.time, c.value, c.ramp) for c in load.changes)
    )
    return load_table_parameters(table)


def load_schedule_fmu(scenario: Scenario) -> Path:
    """The LoadSchedule FMU of the scenario's package: the native one (of the scenario's FMI
    version) when its blocks are native (``[fmus] kind = "native"``), so that a package of
    native FMUs has no Python FMU at all; the pythonfmu one (FMI 2.0) otherwise."""
    if scenario.fmus.kind == "native":
        from ..unit.fmu_sets import built_fmus

        return built_fmus("native", scenario.fmus.fmi)[LOAD_SCHEDULE]
    from hydrocosim.fmus.build import ensure_load_schedule

    return ensure_load_schedule()
