"""FMU shell of block A, penstock + turbine (MODEL.md §7.1): a thin wrapper over
:class:`fmus.physics.blocks.PenstockTurbineModel`."""

from __future__ import annotations

import math

from pythonfmu.enums import Fmi2Status

from fmus.fmi2_units import Fmi2SlaveWithUnits
from fmus.physics.blocks import PenstockTurbineModel
from fmus.physics.errors import ModelRangeError
from fmus.slave_support import (
    non_finite,
    register_catalogue_parameters,
    register_common_parameters,
    register_inputs,
    register_outputs,
)


class PenstockTurbine(Fmi2SlaveWithUnits):
    """Rigid-water-column penstock and surface-cluster Francis turbine (paper Eq. 2-4, 8, 28)."""

    description = ("Penstock (rigid water column) and surface-cluster turbine of Sun et al.; "
                   "inputs speed and guide-vane opening, outputs torque, flow and head")
    author = "hydrocosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_catalogue_parameters(self, "PenstockTurbine")
        register_common_parameters(self)
        register_inputs(self, [
            ("speed", "pu", 0.0, "Rotational speed: deviation x or per-unit X of rated"),
            ("opening", "pu", 0.0, "Guide-vane opening: deviation y or per-unit Y of rated"),
        ])
        register_outputs(self, [
            ("torque", "pu", "Turbine torque: deviation m_t or per-unit M of rated"),
            ("flow", "pu", "Turbine flow: deviation q or per-unit Q of rated"),
            ("head", "pu", "Turbine head: deviation h or per-unit H of rated"),
        ])
        self._model = PenstockTurbineModel(self.T_w, self.formulation)

    def _reset(self) -> None:
        # the surface cluster integrates from the rated point (Eq. 1): the region state starts
        # there, so a start at another opening shifts D as the path through the limits requires
        self._model = PenstockTurbineModel(self.T_w, self.formulation)

    def enter_initialization_mode(self):
        self._reset()

    def exit_initialization_mode(self):
        self._reset()

    # outputs never raise: outside the model's range they are NaN, which the master reports
    @property
    def torque(self) -> float:
        try:
            return self._model.outputs(self.speed, self.opening)[0]
        except ModelRangeError:
            return math.nan

    @property
    def flow(self) -> float:
        return self._model.flow

    @property
    def head(self) -> float:
        try:
            return self._model.head(self._model.flow, self.speed, self.opening)
        except ModelRangeError:
            return math.nan

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            self._model.step(self.speed, self.opening, step_size, self.substep)
        except ModelRangeError as exc:
            self.log(f"PenstockTurbine: {exc} in the step to t = "
                     f"{current_time + step_size:.6g} s", Fmi2Status.error)
            return False
        if non_finite((self._model.flow, self._model.offset)):
            self.log(f"PenstockTurbine: flow is {self._model.flow} at t = "
                     f"{current_time + step_size:.6g} s", Fmi2Status.error)
            return False
        return True
