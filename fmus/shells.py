"""What the FMI 2.0 (pythonfmu) and FMI 3.0 (pythonfmu3) shells of each block have in common:
the outputs, initialisation and ``do_step``, over the block models of
:mod:`hydrocosim.fmus.physics.blocks`.

A shell is ``class Block(BlockCore, <FMI base>)``: it registers the variables of
:mod:`hydrocosim.fmus.interface` (the one definition of every block's interface, which the
native FMUs' generator reads too) with its FMI library's classes, defines
``log_error``/``log_discard``/``log_warning`` and calls :meth:`setup_core` at the end of
``__init__``. Nothing
here imports pythonfmu or pythonfmu3.

The native FMUs (:mod:`hydrocosim.fmus.native`, C) implement the same behaviour: a change here
is a change there (``tests/test_native_*.py`` hold them together).

Outputs never raise (a getter that raises fails ``getReal`` with Fatal): outside the model's
range they are NaN, which a master reports with the variable and the time, and ``do_step``
returns False (Discard) with a message logged with status Discard (category
``logStatusDiscard``). Parameters may be set in initialisation mode (some tools do, after
entering it): while in it, outputs are computed from a model rebuilt with the current
parameters.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar, Protocol

from . import interface
from .physics.blocks import GovernorServoModel, PenstockTurbineModel, ShaftingBlock
from .physics.characteristic_blocks import CharacteristicPenstockTurbineModel
from .physics.errors import ModelRangeError
from .physics.formulation import Formulation
from .physics.suter import SuterTable
from .physics.suter_file import read_table
from .physics.turbine import PARAMETER_NAMES as RUNNER_PARAMETERS
from .physics.turbine import RunnerParameterError, SurfaceCluster
from .tables import closure_law_of

_UNDEFINED = (ArithmeticError, ValueError)
"""What the models raise outside their range: ModelRangeError (an ArithmeticError) at the air
gap, the seal clearance, the oil-film limit or e_qh = 0, ZeroDivisionError, OverflowError, and
ValueError (math domain errors)."""


def finite_start(start_time: float) -> float:
    """The experiment's start time, refused (``ValueError``: the set-up call fails) unless
    finite: the clocks of a closure law and of the MOC start there."""
    x = float(start_time)
    if not math.isfinite(x):
        raise ValueError(f"the start time must be a finite number of seconds, got {x}")
    return x


def check_step(block: str, current_time: float, step_size: float) -> None:
    """Refuse (``ValueError``: ``doStep`` fails) a communication step that is not a finite
    number >= 0 or a time that is not finite, as the native FMUs do."""
    if not (step_size >= 0.0 and math.isfinite(step_size) and math.isfinite(current_time)):
        raise ValueError(
            f"{block}: doStep needs a finite time and a finite step >= 0, got "
            f"t = {current_time:g} s, step {step_size:g} s"
        )


class FmiShellLogging(Protocol):
    """What a core needs of its shell's FMI base: logging with a status (pythonfmu's and
    pythonfmu3's ``log`` with Error, Discard or Warning; :mod:`.fmi2_units`,
    :mod:`.fmi3_support`)."""

    def log_error(self, message: str) -> None:
        """Log ``message`` with status Error."""
        ...

    def log_discard(self, message: str) -> None:
        """Log ``message`` with status Discard (a step that leaves the model's range)."""
        ...

    def log_warning(self, message: str) -> None:
        """Log ``message`` with status Warning."""
        ...


class _Core:
    """Initialisation-mode handling shared by the three cores.

    The attributes a core reads (its parameters, inputs and ``formulation``/``substep``) are
    set by its shell, which registers one FMU variable per attribute from
    :mod:`.interface`; they are declared here and in each core as annotations only, for the
    type checker: at run time they are the shell's.
    """

    # the shell's FMI base provides log_error, log_discard and log_warning(message)
    # (:class:`FmiShellLogging`); it comes after the core in the method resolution order, so
    # the core declares them without defining them
    log_error: Callable[[str], None]
    log_discard: Callable[[str], None]
    log_warning: Callable[[str], None]
    formulation: int
    """1 deviation, 2 per-unit (Integer parameter, :data:`.interface.FORMULATION`)."""
    substep: float
    """Maximum internal RK4 substep [s] (Real parameter)."""
    _in_init = False
    _state_attributes: ClassVar[tuple[str, ...]] = ()
    """What changes while the FMU steps: its inputs and the block model (each core names
    them); ``fmi2GetFMUstate`` copies them, ``fmi2SetFMUstate`` puts copies back."""

    _table: SuterTable | None = None
    resources: str | None = None
    """The FMU's resources folder (set by pythonfmu and pythonfmu3)."""

    def _characteristic_table(self, block: str) -> SuterTable:
        """The characteristic table of the FMU's resources, read once per instance; a
        ``ValueError`` with the reason (logged) if it is missing or malformed."""
        if self._table is None:
            folder = getattr(self, "resources", None)
            path = Path(folder) / interface.CHARACTERISTIC_RESOURCE if folder else None
            try:
                if path is None or not path.is_file():
                    raise ValueError(
                        f"characteristic_turbine = true needs the table resources/"
                        f"{interface.CHARACTERISTIC_RESOURCE}, which this FMU does not carry "
                        f'(an FMU built with a table: [fmus] turbine = "characteristic")'
                    )
                self._table = read_table(path)
            except (OSError, ValueError) as exc:
                msg = f"{block}: {exc}"
                self.log_error(msg)
                raise ValueError(msg) from None
        return self._table

    def _reset(self) -> None:
        """Rebuild the block model from the parameters (each core defines it)."""
        raise NotImplementedError

    # -- the FMU state (canGetAndSetFMUstate): pythonfmu calls these two ---------------------
    def _get_fmu_state(self) -> dict[str, Any]:
        """A copy of the FMU's state: the inputs and a shallow copy of the model object
        (the models replace their state attributes when they step, never change them in
        place, so the copy keeps the values of now)."""
        return {name: copy.copy(getattr(self, name)) for name in self._state_attributes}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        """Go back to a state of :meth:`_get_fmu_state` (a copy again: the saved state may be
        restored once more)."""
        for name, value in state.items():
            setattr(self, name, copy.copy(value))

    @property
    def _formulation(self) -> Formulation:
        """The formulation's name, as the physics takes it."""
        return interface.FORMULATION.label(self.formulation)  # type: ignore[return-value]

    def setup_core(self) -> None:
        """Build the model from the default parameters (call at the end of ``__init__``)."""
        self._reset()

    def enter_initialization_mode(self, *args: Any, **kwargs: Any) -> None:
        self._in_init = True
        self._reset()

    def exit_initialization_mode(self) -> None:
        self._in_init = False
        self._reset()

    def _fresh(self) -> None:
        """In initialisation mode, rebuild from the parameters as they are now."""
        if self._in_init:
            self._reset()

    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        finite_start(start_time)


class PenstockTurbineCore(_Core):
    """Block A: rigid-water-column penstock and surface-cluster turbine (Eq. 2-4, 8, 28)."""

    T_w: float
    """Penstock flow inertia time constant [s]; the runner's coefficients of Eq. 2 are
    attributes of their catalogue names too (:data:`~.physics.turbine.PARAMETER_NAMES`)."""
    characteristic_turbine: bool
    """The characteristic turbine of the resources' table (True) or the surface cluster."""
    speed: float
    opening: float
    inlet_head: float
    _state_attributes = ("speed", "opening", "inlet_head", "_model")
    _model: PenstockTurbineModel | CharacteristicPenstockTurbineModel

    def _reset(self) -> None:
        if self.characteristic_turbine:
            table = self._characteristic_table("PenstockTurbine")
            try:
                self._model = CharacteristicPenstockTurbineModel(table, self.T_w, self._formulation)
            except ValueError as exc:
                msg = f"PenstockTurbine: {exc}"
                self.log_error(msg)
                raise ValueError(msg) from None
            return
        # the surface cluster integrates from the rated point (Eq. 1): the region state starts
        # there, so a start at another opening shifts D as the path through the limits requires
        runner = SurfaceCluster.from_mapping({n: getattr(self, n) for n in RUNNER_PARAMETERS})
        try:
            self._model = PenstockTurbineModel(self.T_w, runner, self._formulation)
        except RunnerParameterError as exc:
            # pythonfmu drops the log queue of a call that raises: the reason goes in the error
            msg = f"PenstockTurbine: {exc}"
            self.log_error(msg)
            raise ValueError(msg) from None

    def _undefined(self, name: str, exc: Exception) -> float:
        self.log_warning(f"PenstockTurbine: output {name} is undefined at the current state: {exc}")
        return math.nan

    @property
    def torque(self) -> float:
        self._fresh()
        try:
            return self._model.outputs(self.speed, self.opening)[0]
        except ModelRangeError as exc:
            return self._undefined("torque", exc)

    @property
    def flow(self) -> float:
        self._fresh()
        return self._model.flow

    @property
    def head(self) -> float:
        self._fresh()
        model = self._model
        try:
            if isinstance(model, CharacteristicPenstockTurbineModel):
                return model.outputs(self.speed, self.opening)[2]  # the step's mean head
            return model.head(model.flow, self.speed, self.opening)
        except ModelRangeError as exc:
            return self._undefined("head", exc)

    def do_step(self, current_time: float, step_size: float) -> bool:
        check_step("PenstockTurbine", current_time, step_size)
        t_end = current_time + step_size
        try:
            self._model.step(self.speed, self.opening, step_size, self.substep, self.inlet_head)
        except ModelRangeError as exc:
            self.log_discard(f"PenstockTurbine: {exc} in the step to t = {t_end:.6g} s")
            return False
        offset = getattr(self._model, "offset", 0.0)  # the surface cluster's region offset D
        if not (math.isfinite(self._model.flow) and math.isfinite(offset)):
            self.log_discard(f"PenstockTurbine: flow is {self._model.flow} at t = {t_end:.6g} s")
            return False
        return True


class GovernorServoCore(_Core):
    """Block B: PID governor and servomotor (Eq. 6-7), or a prescribed closure law."""

    k_p: float
    k_i: float
    k_d: float
    T_y: float
    mode: int
    closure_law_points: int
    closure_law_time: list[float]
    closure_law_opening: list[float]
    speed: float
    angular_acceleration: float
    _start_time = 0.0
    _state_attributes = ("speed", "angular_acceleration", "_model")

    def _reset(self) -> None:
        mode = interface.GOVERNOR_MODE.label(self.mode)
        law = None
        if mode == "law":
            law = closure_law_of(
                self.closure_law_points, self.closure_law_time, self.closure_law_opening
            )
        self._model = GovernorServoModel(
            self.k_p, self.k_i, self.k_d, self.T_y, self._formulation, mode, law
        )
        self._model.time = self._start_time

    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        self._start_time = finite_start(start_time)

    @property
    def opening(self) -> float:
        self._fresh()
        return self._model.opening()

    @property
    def opening_rate(self) -> float:
        self._fresh()
        return self._model.opening_rate(self.speed, self.angular_acceleration)

    def do_step(self, current_time: float, step_size: float) -> bool:
        check_step("GovernorServo", current_time, step_size)
        t_end = current_time + step_size
        self._model.time = current_time  # the law's clock follows the master's
        self._model.step(
            self.speed, self.angular_acceleration, step_size, self.substep, t_end=t_end
        )
        if not all(math.isfinite(v) for v in self._model.state):
            self.log_discard(f"GovernorServo: servo state {self._model.state} at t = {t_end:.6g} s")
            return False
        return True


class ShaftingCore(_Core):
    """Block C: Lagrangian rotor shafting (Eq. 9-27) with the unit's speed equation."""

    start_on_rated_orbit: bool
    torque: float
    load_torque: float
    flow: float
    head: float
    _steps = 0
    _cache_key: tuple | None = None
    _cache: tuple[float, float, float] = (0.0, 0.0, 0.0)
    _state_attributes = (
        "torque",
        "load_torque",
        "flow",
        "head",
        "_block",
        "_steps",
        "_cache_key",
        "_cache",
    )

    def _reset(self) -> None:
        names = interface.parameter_names("Shafting")
        values = {name: getattr(self, name) for name in names}
        formulation, on_orbit = self._formulation, bool(self.start_on_rated_orbit)
        try:
            self._block = ShaftingBlock(values, formulation, on_orbit)
        except ModelRangeError as exc:
            # pythonfmu drops the log queue of a call that raises, so the reason must be in
            # the exception itself (its repr reaches the master in the Fatal log message)
            msg = "Shafting: " + ShaftingBlock.start_failure(values, formulation, exc)
            self.log_error(msg)
            raise type(exc)(msg) from None
        self._cache_key = None

    def _accelerations(self) -> tuple[float, float, float]:
        self._fresh()
        key = (self._steps, self.torque, self.load_torque, self.flow, self.head)
        if key != self._cache_key:
            self._cache = self._block.accelerations(
                self.torque, self.load_torque, self.flow, self.head
            )
            self._cache_key = key
        return self._cache

    def _undefined(self, name: str, exc: Exception) -> float:
        self.log_warning(f"Shafting: output {name} is undefined at the current state: {exc}")
        return math.nan

    def _state(self) -> list[float]:
        self._fresh()
        return self._block.state

    @property
    def speed(self) -> float:
        return self._state()[0]

    @property
    def angular_acceleration(self) -> float:
        return self._acceleration_output(0, "angular_acceleration")

    @property
    def omega(self) -> float:
        state = self._state()  # first: in initialisation mode it rebuilds the block
        return self._block.model.omega(state[0])

    @property
    def theta(self) -> float:
        return self._state()[1]

    @property
    def x1(self) -> float:
        return self._state()[2]

    @property
    def y1(self) -> float:
        return self._state()[3]

    @property
    def x2(self) -> float:
        return self._runner_output(0, "x2")

    @property
    def y2(self) -> float:
        return self._runner_output(1, "y2")

    @property
    def r1(self) -> float:
        return self._runner_output(2, "r1")

    @property
    def r2(self) -> float:
        return self._runner_output(3, "r2")

    @property
    def reaction_torque(self) -> float:
        return self._acceleration_output(1, "reaction_torque")

    def _runner_output(self, index: int, name: str) -> float:
        """Output ``index`` of :meth:`ShaftingModel.runner_outputs` (x2, y2, r1, r2)."""
        try:
            state = self._state()
            return self._block.model.runner_outputs(state)[index]
        except _UNDEFINED as exc:
            return self._undefined(name, exc)

    def _acceleration_output(self, index: int, name: str) -> float:
        """Output ``index`` of :meth:`ShaftingModel.acceleration_outputs` (angular
        acceleration, reaction torque)."""
        try:
            accelerations = self._accelerations()
            return self._block.model.acceleration_outputs(self._block.state, *accelerations)[index]
        except _UNDEFINED as exc:
            return self._undefined(name, exc)

    def do_step(self, current_time: float, step_size: float) -> bool:
        check_step("Shafting", current_time, step_size)
        t_end = current_time + step_size
        block = self._block
        before = block.state
        try:
            block.step(self.torque, self.load_torque, self.flow, self.head, step_size, self.substep)
            # RK4 never evaluates the end of a step: it may end past a singularity
            block.model.check_state(block.state)
        except _UNDEFINED as exc:
            block.state = before  # outputs stay those of the last good communication point
            self.log_discard(f"Shafting: {exc} in the step to t = {t_end:.6g} s")
            return False
        self._steps += 1
        return True
