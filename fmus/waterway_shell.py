"""Shell core of the Waterway FMU (FMI 2.0 and 3.0), a sibling of :mod:`.shells`: the
variables of :mod:`.interface` (the flows of up to eight outlets in, the manifold head, tank
level and flows out) over :class:`~hydrocosim.fmus.physics.waterway.WaterwayModel`.

Same conventions as the other cores: outputs never raise (NaN outside the model's range),
``do_step`` logs and returns False (Discard) when the model leaves its range (a tank level
outside [z_min, z_max], a non-finite state), bad parameters are refused with one logged line
when the model is built (initialisation mode).
"""

from __future__ import annotations

import math

from . import interface
from .physics.errors import ModelRangeError
from .physics.waterway import WaterwayModel, WaterwayOutputs, WaterwayParameters, flow_input_names
from .shells import _Core

NAME = "Waterway"
_FLOWS = tuple(flow_input_names(interface.WATERWAY_MAX_OUTLETS))
_UNDEFINED = WaterwayOutputs(math.nan, math.nan, math.nan, math.nan, math.nan)


class WaterwayCore(_Core):
    """Tunnel (rigid or elastic), surge tank and manifold of a plant."""

    surge_tank: bool
    elastic_tunnel: bool
    outlets: int
    _start_time = 0.0
    _cache_key: tuple | None = None
    _cache: WaterwayOutputs = _UNDEFINED

    def _reset(self) -> None:
        values = {name: getattr(self, name) for name in interface.parameter_names(NAME)}
        try:
            params = WaterwayParameters.from_mapping(
                values, self.outlets, bool(self.surge_tank), bool(self.elastic_tunnel)
            )
            self._model = WaterwayModel(params, self._formulation, self._start_time)
        except ValueError as exc:
            # pythonfmu drops the log queue of a call that raises: the reason goes in the error
            msg = f"{NAME}: {exc}"
            self.log_error(msg)
            raise ValueError(msg) from None
        self._cache_key = None

    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        self._start_time = float(start_time)

    def _flows(self) -> list[float]:
        return [getattr(self, name) for name in _FLOWS]

    def _outputs(self) -> WaterwayOutputs:
        self._fresh()
        model = self._model
        flows = self._flows()
        key = (model.time, model.tank, *flows)
        if key != self._cache_key:
            try:
                self._cache = model.outputs(flows)
            except ModelRangeError:
                self._cache = _UNDEFINED
            self._cache_key = key
        return self._cache

    @property
    def manifold_head(self) -> float:
        return self._outputs().manifold_head

    @property
    def tank_level(self) -> float:
        return self._outputs().tank_level

    @property
    def tunnel_flow(self) -> float:
        return self._outputs().tunnel_flow

    @property
    def tank_flow(self) -> float:
        return self._outputs().tank_flow

    @property
    def outflow(self) -> float:
        return self._outputs().outflow

    def do_step(self, current_time: float, step_size: float) -> bool:
        t_end = current_time + step_size
        model = self._model
        model.time = current_time  # the model's clock follows the master's
        try:
            model.step(self._flows(), step_size, self.substep)
        except ModelRangeError as exc:
            self.log_error(f"{NAME}: {exc} in the step to t = {t_end:.6g} s")
            return False
        self._cache_key = None
        return True
