"""Shell core of the ElasticPenstockTurbine FMU (FMI 2.0 and 3.0), a sibling of
:mod:`.shells`: the PenstockTurbine interface (variables in :mod:`.interface`) over
:class:`~hydrocosim.fmus.physics.elastic.ElasticPenstockTurbineModel`.

Same conventions as the other cores: outputs never raise (NaN outside the model's range),
``do_step`` logs and returns False (Discard) when the model leaves its range (the turbine's
e_qh <= 0, a non-finite state, a surge-tank level outside the tank), bad parameters are refused
with one logged line when the model is built (initialisation mode).
"""

from __future__ import annotations

import math

from . import interface
from .physics.elastic import ElasticPenstockParameters, ElasticPenstockTurbineModel
from .physics.errors import ModelRangeError
from .physics.turbine import SurfaceCluster
from .shells import _Core, check_step, finite_start

NAME = "ElasticPenstockTurbine"


class ElasticPenstockTurbineCore(_Core):
    """Block A, elastic: MOC penstock (reservoir, or tunnel and surge tank) and turbine."""

    surge_tank: bool
    moc_step: float
    speed: float
    opening: float
    _start_time = 0.0
    _cache_key: tuple | None = None
    _cache: tuple[float, float, float] = (math.nan, math.nan, math.nan)

    def _reset(self) -> None:
        values = {name: getattr(self, name) for name in interface.parameter_names(NAME)}
        try:
            params = ElasticPenstockParameters.from_mapping(
                values, bool(self.surge_tank), float(self.moc_step)
            )
            runner = SurfaceCluster.from_mapping(values)
            self._model = ElasticPenstockTurbineModel(
                params, runner, self._formulation, self._start_time
            )
        except ValueError as exc:
            # pythonfmu drops the log queue of a call that raises: the reason goes in the error
            msg = f"{NAME}: {exc}"
            self.log_error(msg)
            raise ValueError(msg) from None
        self._cache_key = None

    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        self._start_time = finite_start(start_time)

    def _outputs(self) -> tuple[float, float, float]:
        self._fresh()
        model = self._model
        key = (model.time, model.level_index, self.speed, self.opening)
        if key != self._cache_key:
            try:
                self._cache = model.outputs(self.speed, self.opening)
            except ModelRangeError:
                self._cache = (math.nan, math.nan, math.nan)
            self._cache_key = key
        return self._cache

    @property
    def torque(self) -> float:
        return self._outputs()[0]

    @property
    def flow(self) -> float:
        return self._outputs()[1]

    @property
    def head(self) -> float:
        return self._outputs()[2]

    @property
    def tank_level(self) -> float:
        self._fresh()
        return self._model.tank_level

    def do_step(self, current_time: float, step_size: float) -> bool:
        check_step(NAME, current_time, step_size)
        t_end = current_time + step_size
        model = self._model
        model.time = current_time  # the model's clock follows the master's
        try:
            model.step(self.speed, self.opening, step_size)
        except ModelRangeError as exc:
            self.log_discard(f"{NAME}: {exc} in the step to t = {t_end:.6g} s")
            return False
        self._cache_key = None
        return True
