"""A plant of several units on one waterway as one ODE: the monolithic reference of a plant
(docs/plant.md), assembled from the units' :class:`~.coupled.CoupledSystem` and the Waterway's
equations, the same functions the FMUs run.

State vector: each unit's nine states (:mod:`.coupled`) in unit order, then the rigid tunnel's
flow Q_t [m^3/s] and the tank level z [m]. Each unit's penstock takes the per-unit manifold head
H_m/H_r as its inlet head; the manifold head is algebraic in the states
(H_m = z + k_s Q_s|Q_s|, Q_s = Q_t - the sum of the penstock flows). Without a waterway the
units are independent, each behind its own reservoir.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from . import penstock, surge_tank
from .coupled import CoupledSystem
from .waterway import WaterwayParameters, manifold_outflow

#: Outputs of the Waterway, as ``Waterway.variable``.
WATERWAY_OUTPUTS = (
    "Waterway.manifold_head",
    "Waterway.tank_level",
    "Waterway.tunnel_flow",
    "Waterway.tank_flow",
    "Waterway.outflow",
)

UNIT_STATES = 9
"""States of one unit (:class:`~.coupled.CoupledSystem`)."""


class PlantSystem:
    """Right-hand side of a plant: N units and, optionally, the rigid-tunnel waterway."""

    def __init__(
        self,
        units: Sequence[CoupledSystem],
        prefixes: Sequence[str],
        waterway: WaterwayParameters | None = None,
    ):
        """``units`` in outlet order, named by ``prefixes`` (``unit1``, ...); ``waterway`` with
        a rigid tunnel and a surge tank, or ``None`` (each unit behind its own reservoir)."""
        if len(units) != len(prefixes) or not units:
            raise ValueError("a plant needs one prefix per unit and at least one unit")
        if waterway is not None:
            if waterway.elastic_tunnel or not waterway.surge_tank:
                raise ValueError("the monolithic plant has the rigid tunnel with a surge tank only")
            if waterway.outlets != len(units):
                raise ValueError(
                    f"the waterway has {waterway.outlets} outlets for {len(units)} units"
                )
            formulations = {u.formulation for u in units}
            if len(formulations) != 1:
                raise ValueError("the units of a plant share one formulation")
        self.units = list(units)
        self.prefixes = list(prefixes)
        self.waterway = waterway
        self.tank = waterway.tank() if waterway is not None else None
        self.output_names: list[str] = [
            f"{p}.{name}" for p in self.prefixes for name in CoupledSystem.output_names
        ]
        if waterway is not None:
            self.output_names += WATERWAY_OUTPUTS

    def initial_state(self) -> list[float]:
        """Every unit at its rated state, the tunnel at the rated outflow, the tank steady."""
        out = [x for u in self.units for x in u.initial_state()]
        if self.waterway is not None and self.tank is not None:
            steady = surge_tank.steady_tank_state(self.tank, self.waterway.rated_outflow)
            out += [steady.tunnel_flow, steady.level]
        return out

    def _slice(self, k: int, s: Sequence[float]) -> Sequence[float]:
        return s[UNIT_STATES * k : UNIT_STATES * (k + 1)]

    def manifold(self, s: Sequence[float]) -> tuple[float, float, float, float]:
        """(per-unit manifold head, tunnel flow, tank flow, outflow) at the state ``s``."""
        w, tank = self.waterway, self.tank
        if w is None or tank is None:
            return penstock.RESERVOIR_INLET_HEAD, 0.0, 0.0, 0.0
        flows = [s[UNIT_STATES * k] for k in range(len(self.units))]
        outflow = manifold_outflow(flows, w.Q_r, w.outlets, self.units[0].formulation)
        tunnel = s[UNIT_STATES * len(self.units)]
        level = s[UNIT_STATES * len(self.units) + 1]
        tank_flow = tunnel - outflow
        head = surge_tank.junction_head(level, tank_flow, tank)
        return head / w.H_r, tunnel, tank_flow, outflow

    def evaluate(self, t: float, s: Sequence[float]) -> tuple[list[float], dict[str, float]]:
        """Derivatives and the outputs of every block at (t, s)."""
        inlet, tunnel, tank_flow, outflow = self.manifold(s)
        deriv: list[float] = []
        out: dict[str, float] = {}
        for prefix, unit, k in zip(self.prefixes, self.units, range(len(self.units)), strict=True):
            d, values = unit.evaluate(t, self._slice(k, s), inlet)
            deriv += d
            out.update({f"{prefix}.{name}": v for name, v in values.items()})
        if self.waterway is not None and self.tank is not None:
            level = s[UNIT_STATES * len(self.units) + 1]
            deriv += surge_tank.tunnel_tank_derivatives(tunnel, level, outflow, self.tank)
            out.update(
                zip(
                    WATERWAY_OUTPUTS,
                    (inlet, level, tunnel, tank_flow, outflow),
                    strict=True,
                )
            )
        return deriv, out

    def rhs(self, t: float, s: Sequence[float]) -> list[float]:
        """d/dt of the state vector (``ArithmeticError`` on a non-finite derivative)."""
        deriv = self.evaluate(t, s)[0]
        if not math.isfinite(sum(deriv)):
            raise ArithmeticError(f"non-finite derivative {deriv} at t = {t:.9g} s")
        return deriv

    def breakpoints(self) -> set[float]:
        """Every unit's load and closure-law breakpoints."""
        return set().union(*(u.breakpoints() for u in self.units))

    def _shifted(self, k: int, event: Callable) -> Callable[[float, Sequence[float]], float]:
        return lambda t, s: event(t, self._slice(k, s))

    def region_events(self) -> list[Callable[[float, Sequence[float]], float]]:
        """Every unit's region-switch events."""
        return [self._shifted(k, ev) for k, u in enumerate(self.units) for ev in u.region_events()]

    def standstill_events(self) -> list[Callable[[float, Sequence[float]], float]]:
        """Every unit's standstill event (the first one ends the run)."""
        return [
            self._shifted(k, ev) for k, u in enumerate(self.units) for ev in u.standstill_events()
        ]

    @property
    def discrete_state(self) -> tuple:
        """Every unit's torque offset D and region."""
        return tuple(u.discrete_state for u in self.units)

    @discrete_state.setter
    def discrete_state(self, value: tuple) -> None:
        for u, d in zip(self.units, value, strict=True):
            u.discrete_state = d

    def restart_state(self, t: float, s: Sequence[float]) -> list[float]:
        """The state an integration segment starts from: ``s`` (the units have the surface
        cluster, which needs no reset at a restart)."""
        return list(s)

    def switch_region(self, t: float, s: Sequence[float]) -> None:
        """Bring every unit's region and offset D up to date (see
        :meth:`~.coupled.CoupledSystem.switch_region`: the region of the opening 1 ns ahead)."""
        dt = 1e-9
        ds = self.rhs(t, s)
        ahead = [si + dt * di for si, di in zip(s, ds, strict=True)]
        for k, unit in enumerate(self.units):
            unit.switch_to(unit.opening_region(t + dt, self._slice(k, ahead)), self._slice(k, s)[3])
