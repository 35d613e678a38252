"""FMU shell of block C, rotor shafting + speed equation (MODEL.md §7.1): a thin wrapper over
:class:`fmus.physics.blocks.ShaftingBlock`."""

from __future__ import annotations

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability
from pythonfmu.enums import Fmi2Status

from fmus.fmi2_units import Fmi2SlaveWithUnits
from fmus.physics import shaft_forces as sf
from fmus.physics.blocks import ShaftingBlock
from fmus.physics.shaft_forces import ShaftModelRangeError
from fmus.slave_support import (
    non_finite,
    register_catalogue_parameters,
    register_common_parameters,
    register_inputs,
    register_outputs,
)

_UNDEFINED = (ArithmeticError, ValueError)
"""What the shaft model raises outside its range: ShaftModelRangeError (an ArithmeticError) at
the air gap, the seal clearance or the oil-film limit, ZeroDivisionError, OverflowError, and
ValueError (math domain errors)."""


class Shafting(Fmi2SlaveWithUnits):
    """Lagrangian rotor-shafting model (Eq. 9-27) with the unit's speed equation."""

    description = ("Hydro-generator shafting: lateral rotor/runner motion under damping, rub, "
                   "UMP, oil film, hydraulic, blade, pulsation and seal forces, coupled to the "
                   "rotation (speed equation) by Lagrange's equations")
    author = "hydrocosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._names = register_catalogue_parameters(self, "Shafting")
        register_common_parameters(self)
        self.start_on_rated_orbit = True
        self.register_variable(Boolean(
            "start_on_rated_orbit", causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed,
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
        self._block = self._make_block()
        self._steps = 0  # identifies the state for the acceleration cache
        self._cache_key: tuple | None = None
        self._cache: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def _make_block(self) -> ShaftingBlock:
        values = {name: getattr(self, name) for name in self._names}
        try:
            return ShaftingBlock(values, self.formulation, bool(self.start_on_rated_orbit))
        except ShaftModelRangeError as exc:
            # pythonfmu drops the log queue of a call that raises, so the reason must be in the
            # exception itself (its repr reaches the master in the Fatal log message)
            msg = self._start_failure(values, exc)
            self.log(msg, Fmi2Status.error)
            raise ShaftModelRangeError(msg) from None

    def _start_failure(self, values: dict[str, float], exc: Exception) -> str:
        """Why the rated orbit to start on could not be found, naming the parameter."""
        c_s = float(values["c_s"])
        try:  # the same orbit with the seal clearance out of the way
            free = ShaftingBlock({**values, "c_s": max(1.0, 1e3 * c_s)}, self.formulation, True)
            radius = math.hypot(free.state[2], free.state[3])
        except ShaftModelRangeError:
            radius = None
        if radius is not None:
            return (f"Shafting: cannot start on the rated orbit: the seal clearance parameter "
                    f"c_s = {c_s:g} m is too small for the rated orbit of radius r1 = "
                    f"{radius:.4g} m (it must be well above r1: the orbit search starts at "
                    f"rest and overshoots); raise c_s or set start_on_rated_orbit = false "
                    f"({exc})")
        return (f"Shafting: cannot start on the rated orbit: {exc}; check the parameters "
                f"delta0 (air gap) and the forcing, or set start_on_rated_orbit = false")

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

    # outputs never raise (a getter that raises makes fmi2GetReal fail with Fatal): outside the
    # model's range they are NaN, which the master reports with the variable and the time
    def _undefined(self, name: str, exc: Exception) -> float:
        self.log(f"Shafting: output {name} is undefined at the current state: {exc}",
                 Fmi2Status.warning)
        return math.nan

    @property
    def angular_acceleration(self) -> float:
        try:
            return self._accelerations()[0] / self._block.model.params.omega_r
        except _UNDEFINED as exc:
            return self._undefined("angular_acceleration", exc)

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
        try:
            return self._block.model.runner_position(*self._block.state[1:4])[0]
        except _UNDEFINED as exc:
            return self._undefined("x2", exc)

    @property
    def y2(self) -> float:
        try:
            return self._block.model.runner_position(*self._block.state[1:4])[1]
        except _UNDEFINED as exc:
            return self._undefined("y2", exc)

    @property
    def r1(self) -> float:
        return math.hypot(self.x1, self.y1)

    @property
    def r2(self) -> float:
        return math.hypot(self.x2, self.y2)

    @property
    def reaction_torque(self) -> float:
        try:
            _, xdd, ydd = self._accelerations()
            model = self._block.model
            return model.reaction_torque(self._block.state, xdd, ydd) / model.params.M_gB
        except _UNDEFINED as exc:
            return self._undefined("reaction_torque", exc)

    def _check_range(self, state: list[float]) -> None:
        """Raise if ``state`` lies where the force models are undefined (the same conditions
        as :meth:`ShaftingModel.external_force`): RK4 never evaluates the end of a step, so a
        step can end past a singularity that none of its stages reached."""
        if non_finite(state):
            names = ("speed", "theta", "x1", "y1", "dx1/dt", "dy1/dt")
            bad = [n for n, v in zip(names, state, strict=True) if not math.isfinite(v)]
            raise ArithmeticError(f"{', '.join(bad)} not finite")
        p = self._block.model.params
        x, y = state[2], state[3]
        r1 = math.hypot(x, y)
        sf.ump_stiffness(r1, p.R, p.L, p.k_j, p.I_j, p.mu0, p.delta0)  # air gap
        sf.seal_coefficients(r1, 1.0, p.K0, p.D0, p.tau0, p.n_seal, p.b_seal, p.c_s)  # seal
        sf.oil_film_force(x, y, state[4], state[5], 0.0)  # oil film

    def do_step(self, current_time: float, step_size: float) -> bool:
        t_end = current_time + step_size
        block = self._block
        before = block.state
        try:
            block.step(self.torque, self.load_torque, self.flow, self.head, step_size,
                       self.substep)
            self._check_range(block.state)
        except _UNDEFINED as exc:
            block.state = before  # outputs stay those of the last good communication point
            self.log(f"Shafting: {exc} in the step to t = {t_end:.6g} s", Fmi2Status.error)
            return False
        self._steps += 1
        return True
