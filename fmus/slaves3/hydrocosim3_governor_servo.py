"""FMI 3.0 shell of block B, PID governor + servomotor or a prescribed closure law: a thin
wrapper over :class:`fmus.physics.blocks.GovernorServoModel` (same interface as the FMI 2.0
``fmus/slaves/hydrocosim_governor_servo.py``)."""

from __future__ import annotations

import math

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Status, Fmi3Variability, String

from fmus.fmi3_support import (
    register_catalogue_parameters,
    register_common_parameters,
    register_inputs,
    register_outputs,
    register_units,
)
from fmus.physics.blocks import GovernorServoModel
from fmus.physics.governor import ClosureLaw

#: Default law: the paper's case 1.1 (fast-slow two-stage closure in 20 s).
DEFAULT_LAW = "0 1; 4 0.7; 20 0"


class GovernorServo(Fmi3Slave):
    """PID governor in integrated form with servomotor (Eq. 6-7), or guide-vane closure law."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = ("PID governor (u = -k_p x - k_i z - k_d dx/dt) and servomotor "
                            "(dy/dt = (u - y)/T_y), or a piecewise-linear guide-vane closure "
                            "law")
        self.author = "hydrocosim"
        self.version = "0.1.0"
        register_catalogue_parameters(self, "GovernorServo")
        register_common_parameters(self)
        self.mode = "pid"
        self.closure_law = DEFAULT_LAW
        self.register_variable(String(
            "mode", causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed,
            description="'pid': governor and servo in closed loop; 'law': opening follows "
                        "closure_law (governor off, section 5)"))
        self.register_variable(String(
            "closure_law", causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed,
            description="Guide-vane closure law as 'time opening' points separated by ';' "
                        "(time in s increasing, opening per unit in [0, 1]), linear between"))
        register_inputs(self, [
            ("speed", "pu", 0.0, "Rotational speed: deviation x or per-unit X of rated"),
            ("angular_acceleration", "1/s", 0.0, "Speed rate dx/dt, for the derivative action"),
        ])
        register_outputs(self, [
            ("opening", "pu", "Guide-vane opening: deviation y or per-unit Y of rated"),
            ("opening_rate", "1/s", "Opening rate d(opening)/dt: (u - y)/T_y, or the closure "
                                    "law's slope (for input extrapolation by a master)"),
        ])
        register_units(self)
        # pythonfmu3 0.3 does not pass fmi3EnterInitializationMode's startTime to Python:
        # the law's clock starts at 0 until the first doStep sets it (docs/interop.md)
        self._start_time = 0.0
        self._model = self._make_model()

    def _make_model(self) -> GovernorServoModel:
        law = ClosureLaw.parse(self.closure_law) if self.mode == "law" else None
        model = GovernorServoModel(self.k_p, self.k_i, self.k_d, self.T_y, self.formulation,
                                   self.mode, law)
        model.time = self._start_time
        return model

    def enter_initialization_mode(self):
        self._model = self._make_model()

    def exit_initialization_mode(self):
        self._model = self._make_model()

    @property
    def opening(self) -> float:
        return self._model.opening()

    @property
    def opening_rate(self) -> float:
        return self._model.opening_rate(self.speed, self.angular_acceleration)

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._model.step(self.speed, self.angular_acceleration, step_size, self.substep,
                         t_end=current_time + step_size)
        if not all(math.isfinite(v) for v in self._model.state):
            self.log(f"GovernorServo: servo state {self._model.state} at t = "
                     f"{current_time + step_size:.6g} s", Fmi3Status.error)
            return False
        return True
