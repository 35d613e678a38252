"""Plant scenarios: several units on one waterway (docs/plant.md, scenarios/README.md).

A scenario file with ``[[units]]`` (one table per unit) or ``[waterway]`` describes a plant;
without either it is a unit's scenario and keeps its meaning. The plant's ``[scenario]``,
``[coupling]``, ``[guarantee]``, ``[metrics]`` and ``[output]`` are the plant's; its
``[parameters]``, ``[load]``, ``[governor]`` and ``[fmus]`` are the defaults of every unit,
which a unit's own ``parameter_set``, ``parameters`` (added on top), ``load``, ``governor``
and ``fmus`` replace. Each unit becomes a unit's :class:`~hydrocosim.unit.scenario.Scenario`
(:meth:`PlantScenario.unit_scenarios`), validated as a file of its own would be, so that a
unit of a plant means exactly what the same unit alone means.
"""

from __future__ import annotations

import math
import re
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from hydrocosim.fmus.physics.parameters import catalogue, parameter_values
from hydrocosim.fmus.physics.waterway import MAX_OUTLETS

from ..errors import ScenarioError
from .scenario import (
    FmusConfig,
    GovernorConfig,
    LoadConfig,
    ParameterEntry,
    Scenario,
    ScenarioInfo,
    _Section,
    validate_scenario,
)

WATERWAY = "Waterway"
"""The name of the plant's Waterway block (and the prefix of its result columns)."""

WATERWAY_OWN = ("surge_tank", "elastic_tunnel", "outlets")
"""The Waterway's FMU parameters set by ``[waterway]``, never by ``[parameters]``."""

_UNIT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


class UnitConfig(_Section):
    """One ``[[units]]`` table: what this unit has of its own (the plant's sections else)."""

    name: str | None = None
    """The unit's name, the prefix of its blocks and result columns; default ``unit<k>``."""
    parameter_set: str | None = None
    """Named parameter set or parameter set file (relative to the scenario file) of the unit;
    default the plant's ``[scenario] parameter_set``."""
    parameters: dict[str, ParameterEntry] = Field(default_factory=dict)
    """Overrides on top of the plant's ``[parameters]``."""
    load: LoadConfig | None = None
    """The unit's load torque schedule; default the plant's ``[load]``."""
    governor: GovernorConfig | None = None
    """The unit's governor mode or closure law; default the plant's ``[governor]``."""
    fmus: FmusConfig | None = None
    """The unit's FMUs (kind, waterway model, files); default the plant's ``[fmus]``."""

    @field_validator("name")
    @classmethod
    def _identifier(cls, value: str | None) -> str | None:
        if value is not None and (not _UNIT_NAME.fullmatch(value) or value == WATERWAY):
            raise ValueError(
                f"expected an identifier (letters, digits and '_', starting with a letter), "
                f"not {WATERWAY!r}, got {value!r}"
            )
        return value

    @field_validator("parameter_set")
    @classmethod
    def _known_set(cls, value: str | None) -> str | None:
        """A named set or a parameter set file, as ``[scenario] parameter_set``."""
        return None if value is None else ScenarioInfo._known_set(value)


class WaterwayConfig(_Section):
    """``[waterway]``: the headrace tunnel, surge tank and manifold the units share. Its
    catalogue parameters (H_r, Q_r, L_t, D_t, f_t, A_s, k_s, z_max, z_min, a_t, N_t) come from
    the plant's parameter set and ``[parameters]``."""

    outlets: int | None = Field(None, ge=1, le=MAX_OUTLETS)
    """Number of outlets of the manifold; it must equal the number of units (default)."""
    tunnel: Literal["rigid", "elastic"] = "rigid"
    """Headrace tunnel: a rigid water column, or elastic by the method of characteristics."""
    surge_tank: bool = True
    """A surge tank at the junction (simple, or throttled with ``k_s`` > 0); none needs the
    elastic tunnel."""
    fmu: str | None = Field(None, min_length=1)
    """A kind (``pythonfmu``, ``native``) or an FMU file for the Waterway; default the plant's
    ``[fmus] kind``."""
    scale_to_units: bool = False
    """Size the parameter set's tunnel and tank (one unit's) for the N units by similarity:
    tunnel and tank areas times N, friction and throttle such that the head losses at N times
    the flow stay (D_t sqrt(N), f_t sqrt(N), A_s N, k_s/N^2). N identical units then behave as
    one unit behind the unscaled waterway."""

    @model_validator(mode="after")
    def _tank_or_elastic(self) -> WaterwayConfig:
        if not self.surge_tank and self.tunnel == "rigid":
            raise ValueError(
                "surge_tank::a rigid tunnel needs the surge tank: without it the tunnel and the "
                "penstocks are one water column (set surge_tank = true or tunnel = 'elastic')"
            )
        return self


def _unit_name(index: int, unit: UnitConfig) -> str:
    return unit.name or f"unit{index + 1}"


class PlantScenario(Scenario):
    """A scenario of a plant: the unit scenario's sections plus its units and waterway."""

    units: list[UnitConfig] = Field(default_factory=list)
    """The units, in outlet order (``[[units]]``)."""
    waterway: WaterwayConfig | None = None
    """The shared waterway; ``None``: every unit behind its own reservoir, as alone."""

    @model_validator(mode="after")
    def _plant(self) -> PlantScenario:
        if not self.units:
            raise ValueError(
                "units::a plant needs its units: one [[units]] table per unit on the waterway"
            )
        if len(self.units) > MAX_OUTLETS:
            raise ValueError(f"units::expected at most {MAX_OUTLETS} units, got {len(self.units)}")
        names = [_unit_name(k, u) for k, u in enumerate(self.units)]
        for k, name in enumerate(names):
            if name in names[:k]:
                raise ValueError(
                    f"units[{k + 1}].name::expected a name of its own, {name!r} is taken"
                )
        w = self.waterway
        if w is not None and w.outlets is not None and w.outlets != len(self.units):
            more = "more" if w.outlets > len(self.units) else "fewer"
            raise ValueError(
                f"waterway.outlets::expected one outlet per unit ({len(self.units)} units), got "
                f"{w.outlets}: {more} outlets than units"
            )
        if self.coupling.order is not None:
            raise ValueError(
                "coupling.order::a plant's transfer order comes from its FMUs' declared "
                "dependencies; leave it out"
            )
        if self.fmus.turbine != "surface-cluster":
            # the plant's monolithic reference and its units' FMU sets have the surface
            # cluster only (docs/plant.md, Limits)
            raise ValueError(
                f"fmus.turbine::a plant's units have the surface-cluster turbine; expected "
                f'"surface-cluster", got {self.fmus.turbine!r}'
            )
        waterway_only = set(WATERWAY_OWN)
        for name in self.parameters:
            if name in waterway_only:
                raise ValueError(f"parameters.{name}::set through [waterway], not [parameters]")
        for k in range(len(self.units)):
            self._unit_data(k, check=True)
        return self

    @property
    def unit_names(self) -> list[str]:
        """The units' names (result prefixes), in outlet order."""
        return [_unit_name(k, u) for k, u in enumerate(self.units)]

    @property
    def outlets(self) -> int:
        """The number of outlets of the waterway (= the number of units)."""
        return len(self.units)

    def _unit_data(self, k: int, check: bool = False) -> dict[str, Any]:
        unit = self.units[k]
        info = self.scenario.model_dump(exclude_unset=True)
        info["parameter_set"] = unit.parameter_set or self.scenario.parameter_set
        data: dict[str, Any] = {
            "scenario": info,
            "parameters": {**self.parameters, **unit.parameters},
            "coupling": self.coupling.model_dump(exclude={"order"}, exclude_unset=True),
            "load": (unit.load or self.load).model_dump(exclude_unset=True),
            "governor": (unit.governor or self.governor).model_dump(exclude_unset=True),
            "fmus": (unit.fmus or self.fmus).model_dump(exclude_unset=True),
            "guarantee": self.guarantee.model_dump(),
            "metrics": self.metrics.model_dump(),
            "paper": self.paper.model_dump(exclude_unset=True),
        }
        if self.output.interval is not None:
            data["output"] = {"interval": self.output.interval}
        if check:
            try:
                validate_scenario(data)
            except ScenarioError as exc:
                field = _unit_field(exc.field)
                raise ValueError(f"units[{k + 1}].{field}::{exc.expected}") from None
        return data

    def unit_scenarios(self) -> list[Scenario]:
        """Each unit as a unit's scenario (validated), in outlet order."""
        return [validate_scenario(self._unit_data(k)) for k in range(len(self.units))]

    def waterway_overrides(self) -> dict[str, float]:
        """The plant's ``[parameters]`` that are catalogue parameters (the Waterway takes
        those it has)."""
        cat = catalogue()
        return {n: float(v) for n, v in self.parameters.items() if n in cat}

    def waterway_values(self) -> dict[str, float]:
        """The Waterway's catalogue values: the plant's parameter set with its
        ``[parameters]``, scaled for the units with ``[waterway] scale_to_units``
        (:class:`~hydrocosim.fmus.physics.parameters.ParameterError` for an unknown name)."""
        values = parameter_values(
            self.scenario.parameter_set, self.waterway_overrides(), block=WATERWAY
        )
        if self.waterway is not None and self.waterway.scale_to_units:
            n = float(self.outlets)
            values["D_t"] *= math.sqrt(n)
            values["f_t"] *= math.sqrt(n)
            values["A_s"] *= n
            values["k_s"] /= n * n
        return values


def _unit_field(field: str) -> str:
    """A unit scenario's field as the unit's table names it (``scenario.parameter_set`` ->
    ``parameter_set``)."""
    return field.removeprefix("scenario.")


def is_plant_data(data: Any) -> bool:
    """True for the raw data of a plant scenario (``[[units]]`` or ``[waterway]``)."""
    return isinstance(data, dict) and ("units" in data or "waterway" in data)
