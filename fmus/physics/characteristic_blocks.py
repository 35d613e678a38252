"""Block A with the characteristic turbine (:mod:`.characteristic`): the rigid water column and
the elastic penstock, with the interface of the surface-cluster blocks (docs/characteristic.md,
The characteristic turbine).

Inputs speed and opening, outputs torque, flow and head, in the formulation's values
(deviation or per-unit); the table is per-unit of the rated point, so each block converts at
its boundary. Unlike the surface cluster, the characteristic needs no region state: the torque
is a function of the state and the inputs alone.
"""

from __future__ import annotations

from . import characteristic as ch
from .elastic import ElasticPenstockParameters, ElasticPenstockTurbineModel
from .formulation import DEVIATION, Formulation, check_formulation, rated_value, to_per_unit
from .penstock import RESERVOIR_INLET_HEAD
from .suter import SuterTable
from .turbine import SurfaceCluster


def _from_per_unit(value: float, formulation: Formulation) -> float:
    """The formulation's value of a per-unit value: a deviation value - 1, or itself."""
    return value - 1.0 if formulation == DEVIATION else value


class CharacteristicPenstockTurbineModel:
    """Block A, rigid: the water column q' = (h_in - h)/T_w and the characteristic turbine.

    State: the flow q (Q). Inputs speed x (X), opening y (Y). Outputs torque, flow, head.
    The inlet head h_in is the reservoir's, 1 per unit (rated head at zero losses, as the
    rigid column of the paper), or the ``inlet_head`` input of a step (a plant's Waterway).

    The head output is the column's mean head over the last step, h_in - T_w (q_k+1 - q_k)/dt
    (the momentum balance of Eq. 4 over the step; the characteristic's head before the first
    step): where the vanes close the column is stiff (dh/dq ~ 1/Y) and the characteristic's
    head at the new opening of a communication point, with the flow of the old, would jump
    by (Y_k/Y_k+1)^2, an artefact of the opening held over a step (docs/characteristic.md,
    The rigid column). The torque is the characteristic's at the current state and inputs.
    """

    def __init__(self, table: SuterTable, T_w: float, formulation: Formulation = DEVIATION):
        if not T_w > 0.0:
            raise ValueError(f"T_w must be > 0 s, got {T_w}")
        self.table = table
        self.T_w = T_w
        self.formulation = check_formulation(formulation)
        self.flow = rated_value(self.formulation)
        """Flow q (Q), the state [pu]."""
        self.inlet_head = 1.0
        """Per-unit head at the inlet of the column h_in [pu]."""
        self.mean_head: float | None = None
        """Per-unit mean head over the last step [pu]; None before the first."""

    def _per_unit(self, value: float) -> float:
        return to_per_unit(value, self.formulation)

    def head(self, flow: float, speed: float, opening: float) -> float:
        """Head h (H) at the turbine: the characteristic's, the inlet head with the vanes
        closed (the column at rest)."""
        y = self._per_unit(opening)
        if ch.is_closed(y):
            h = self.inlet_head
        else:
            h = ch.characteristic_head(self.table, self._per_unit(flow), self._per_unit(speed), y)
        return _from_per_unit(h, self.formulation)

    def torque(self, flow: float, speed: float, opening: float) -> float:
        """Torque m_t (M) from the characteristic."""
        pu = self._per_unit
        m = ch.characteristic_torque(self.table, pu(flow), pu(speed), pu(opening))
        return _from_per_unit(m, self.formulation)

    def outputs(self, speed: float, opening: float) -> tuple[float, float, float]:
        """(torque, flow, head) at the current state for the given inputs; the head is the
        mean over the last step (the class docstring)."""
        flow = self.flow
        if self.mean_head is None:
            head = self.head(flow, speed, opening)
        else:
            head = _from_per_unit(self.mean_head, self.formulation)
        return self.torque(flow, speed, opening), flow, head

    def step(
        self,
        speed: float,
        opening: float,
        dt: float,
        substep: float,
        inlet_head: float = RESERVOIR_INLET_HEAD,
    ) -> None:
        """Advance the flow over ``dt`` with the inputs held: equal SDIRK substeps
        (:func:`.characteristic.column_step`) of at most ``substep``, shorter where the column
        is stiff (:func:`.characteristic.column_substeps`). ``inlet_head``: the per-unit head
        at the column's inlet h_in (1: this block's reservoir; a plant's Waterway gives it)."""
        self.inlet_head = inlet_head
        pu = self._per_unit
        q, n, y = pu(self.flow), pu(speed), pu(opening)
        count, h = ch.column_substeps(dt, substep, self.table, q, n, y, self.T_w)
        start = q
        for _ in range(count):
            q = ch.column_step(self.table, q, n, y, self.inlet_head, self.T_w, h)
        if dt > 0.0:
            self.mean_head = self.inlet_head - self.T_w * (q - start) / dt
        self.flow = _from_per_unit(q, self.formulation)


class ElasticCharacteristicTurbineModel(ElasticPenstockTurbineModel):
    """Block A, elastic: the MOC penstock of
    :class:`~hydrocosim.fmus.physics.elastic.ElasticPenstockTurbineModel` ending in the
    characteristic turbine (:func:`.characteristic.turbine_node`)."""

    def __init__(
        self,
        table: SuterTable,
        params: ElasticPenstockParameters,
        runner: SurfaceCluster,
        formulation: Formulation = DEVIATION,
        start_time: float = 0.0,
    ):
        """``runner``: the surface cluster of the block's parameters, checked as by the
        surface-cluster block but unused (the region state it keeps has no effect here)."""
        self.table = table
        super().__init__(params, runner, formulation, start_time)

    def head(self, flow: float, speed: float, opening: float) -> float:
        """Relative head h (H) of the turbine at flow q (Q) (the characteristic's; with the
        vanes closed the node's head, which needs the penstock: NaN here)."""
        pu = lambda v: to_per_unit(v, self.formulation)  # noqa: E731
        y = pu(opening)
        if ch.is_closed(y):
            return float("nan")
        h = ch.characteristic_head(self.table, pu(flow), pu(speed), y)
        return _from_per_unit(h, self.formulation)

    def _turbine_node(self, c_plus: float, speed: float, opening: float) -> tuple[float, float]:
        p = self.params
        n, y = to_per_unit(speed, self.formulation), to_per_unit(opening, self.formulation)
        guess = float(self.Q[-1]) / p.Q_r
        return ch.turbine_node(self.table, c_plus, self.B, n, y, p.H_r, p.Q_r, guess)

    def outputs(self, speed: float, opening: float) -> tuple[float, float, float]:
        """(torque, flow, head) now for the given inputs."""
        H, Q = self._turbine_node(self._incoming(), speed, opening)
        h, q = self._relative(H, Q)
        pu = lambda v: to_per_unit(v, self.formulation)  # noqa: E731
        m = ch.characteristic_torque(self.table, Q / self.params.Q_r, pu(speed), pu(opening))
        return _from_per_unit(m, self.formulation), q, h
