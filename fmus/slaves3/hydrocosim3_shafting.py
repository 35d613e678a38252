"""FMI 3.0 shell of block C, rotor shafting + speed equation: a thin wrapper over
:class:`fmus.physics.blocks.ShaftingBlock` (same interface as the FMI 2.0
``fmus/slaves/hydrocosim_shafting.py``)."""

from __future__ import annotations

import math

from pythonfmu3 import Boolean, Fmi3Causality, Fmi3Slave, Fmi3Status, Fmi3Variability

from fmus.fmi3_support import (
    register_catalogue_parameters,
    register_common_parameters,
    register_inputs,
    register_outputs,
    register_units,
)
from fmus.physics.blocks import ShaftingBlock
from fmus.physics.shaft_forces import ShaftModelRangeError


class Shafting(Fmi3Slave):
    """Lagrangian rotor-shafting model (Eq. 9-27) with the unit's speed equation."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = ("Hydro-generator shafting: lateral rotor/runner motion under "
                            "damping, rub, UMP, oil film, hydraulic, blade, pulsation and seal "
                            "forces, coupled to the rotation (speed equation) by Lagrange's "
                            "equations")
        self.author = "hydrocosim"
        self.version = "0.1.0"
        self._names = register_catalogue_parameters(self, "Shafting")
        register_common_parameters(self)
        self.start_on_rated_orbit = True
        self.register_variable(Boolean(
            "start_on_rated_orbit", causality=Fmi3Causality.parameter,
            variability=Fmi3Variability.fixed,
            description="Start on the rated periodic orbit (true) or centred at rest laterally"))
        register_inputs(self, [
            ("torque", "pu", 0.0, "Turbine torque: deviation m_t or per-unit M"),
            ("load_torque", "pu", 0.0, "Load (generator) torque: deviation m_g or per-unit M_g"),
            ("flow", "pu", 0.0, "Turbine flow: deviation q or per-unit Q (hydraulic forces)"),
            ("head", "pu", 0.0, "Turbine head: deviation h or per-unit H (seal, pulsation)"),
        ])
        register_outputs(self, [
            ("speed", "pu", "Rotational speed: deviation x or per-unit X of rated"),
            ("angular_acceleration", "1/s", "Speed rate dx/dt (= theta''/omega_r)"),
            ("omega", "rad/s", "Shaft angular speed omega = d theta/dt"),
            ("theta", "rad", "Shaft rotation angle, wrapped to [0, 2 pi)"),
            ("x1", "m", "Generator rotor centre displacement x1"),
            ("y1", "m", "Generator rotor centre displacement y1"),
            ("x2", "m", "Turbine runner centre displacement x2 = x1 + r cos(theta)"),
            ("y2", "m", "Turbine runner centre displacement y2 = y1 + r sin(theta)"),
            ("r1", "m", "Generator rotor radial displacement sqrt(x1^2 + y1^2)"),
            ("r2", "m", "Turbine runner radial displacement sqrt(x2^2 + y2^2)"),
            ("reaction_torque", "pu", "Lateral reaction torque tau_r/M_gB on the rotation"),
        ])
        register_units(self)
        self._block = self._make_block()
        self._steps = 0  # identifies the state for the acceleration cache
        self._cache_key: tuple | None = None
        self._cache: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def _make_block(self) -> ShaftingBlock:
        values = {name: getattr(self, name) for name in self._names}
        return ShaftingBlock(values, self.formulation, bool(self.start_on_rated_orbit))

    def enter_initialization_mode(self):
        self._block = self._make_block()
        self._cache_key = None

    def exit_initialization_mode(self):
        self._block = self._make_block()
        self._cache_key = None

    def _accelerations(self) -> tuple[float, float, float]:
        key = (self._steps, self.torque, self.load_torque, self.flow, self.head)
        if key != self._cache_key:
            self._cache = self._block.accelerations(self.torque, self.load_torque, self.flow,
                                                    self.head)
            self._cache_key = key
        return self._cache

    @property
    def speed(self) -> float:
        return self._block.state[0]

    @property
    def angular_acceleration(self) -> float:
        return self._accelerations()[0] / self._block.model.params.omega_r

    @property
    def omega(self) -> float:
        return self._block.model.omega(self._block.state[0])

    @property
    def theta(self) -> float:
        return self._block.state[1]

    @property
    def x1(self) -> float:
        return self._block.state[2]

    @property
    def y1(self) -> float:
        return self._block.state[3]

    @property
    def x2(self) -> float:
        return self._block.model.runner_position(*self._block.state[1:4])[0]

    @property
    def y2(self) -> float:
        return self._block.model.runner_position(*self._block.state[1:4])[1]

    @property
    def r1(self) -> float:
        return math.hypot(self.x1, self.y1)

    @property
    def r2(self) -> float:
        return math.hypot(self.x2, self.y2)

    @property
    def reaction_torque(self) -> float:
        _, xdd, ydd = self._accelerations()
        model = self._block.model
        return model.reaction_torque(self._block.state, xdd, ydd) / model.params.M_gB

    def do_step(self, current_time: float, step_size: float) -> bool:
        t_end = current_time + step_size
        try:
            self._block.step(self.torque, self.load_torque, self.flow, self.head, step_size,
                             self.substep)
            self._steps += 1
        except (ShaftModelRangeError, ZeroDivisionError, OverflowError, ValueError) as exc:
            self.log(f"Shafting: {exc} in the step to t = {t_end:.6g} s", Fmi3Status.error)
            return False
        if not all(math.isfinite(v) for v in self._block.state):
            names = ("speed", "theta", "x1", "y1", "dx1/dt", "dy1/dt")
            bad = [n for n, v in zip(names, self._block.state, strict=True)
                   if not math.isfinite(v)]
            self.log(f"Shafting: {', '.join(bad)} not finite at t = {t_end:.6g} s",
                     Fmi3Status.error)
            return False
        return True
