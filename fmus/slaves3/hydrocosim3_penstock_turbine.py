"""FMI 3.0 shell of block A, penstock + turbine: a thin wrapper over
:class:`fmus.physics.blocks.PenstockTurbineModel` (same interface as the FMI 2.0
``fmus/slaves/hydrocosim_penstock_turbine.py``)."""

from __future__ import annotations

import math

from pythonfmu3 import Fmi3Slave, Fmi3Status

from fmus.fmi3_support import (
    register_catalogue_parameters,
    register_common_parameters,
    register_inputs,
    register_outputs,
    register_units,
)
from fmus.physics.blocks import PenstockTurbineModel


class PenstockTurbine(Fmi3Slave):
    """Rigid-water-column penstock and surface-cluster Francis turbine (paper Eq. 2-4, 8, 28)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = ("Penstock (rigid water column) and surface-cluster turbine of Sun "
                            "et al.; inputs speed and guide-vane opening, outputs torque, flow "
                            "and head")
        self.author = "hydrocosim"
        self.version = "0.1.0"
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
        register_units(self)
        self._model = PenstockTurbineModel(self.T_w, self.formulation)

    def _reset(self) -> None:
        self._model = PenstockTurbineModel(self.T_w, self.formulation)

    def enter_initialization_mode(self):
        self._reset()

    def exit_initialization_mode(self):
        self._reset()

    @property
    def torque(self) -> float:
        return self._model.outputs(self.speed, self.opening)[0]

    @property
    def flow(self) -> float:
        return self._model.flow

    @property
    def head(self) -> float:
        return self._model.head(self._model.flow, self.speed, self.opening)

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._model.step(self.speed, self.opening, step_size, self.substep)
        if not (math.isfinite(self._model.flow) and math.isfinite(self._model.offset)):
            self.log(f"PenstockTurbine: flow is {self._model.flow} at t = "
                     f"{current_time + step_size:.6g} s", Fmi3Status.error)
            return False
        return True
