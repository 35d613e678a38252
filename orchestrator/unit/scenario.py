"""Scenario files: TOML (``tomllib``) validated with pydantic (``extra="forbid"``).

:func:`load_scenario` reads a file, applies command-line overrides and returns a
:class:`Scenario`, or raises :class:`ScenarioError` with one line naming the file, the field and
what was expected. The schema is documented in ``scenarios/README.md``.
"""

from __future__ import annotations

import math
import re
import stat
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from hydrocosim.fmus.physics.governor import ClosureLaw
from hydrocosim.fmus.physics.parameters import (
    ParameterError,
    catalogue,
    fmu_parameters,
    is_parameter_set_file,
    number_text,
    parameter_set_names,
    parameter_values,
    read_parameter_set_file,
)
from hydrocosim.fmus.physics.turbine import SurfaceCluster

from ..cosim.connections import VariableRef
from ..cosim.step_control import StepControl
from ..errors import ScenarioError
from .interface import BLOCKS, BlockName
from .loads import LoadChange, LoadSchedule


def _not_a_number(value: float) -> str:
    return "NaN" if math.isnan(value) else str(value)


def _no_bool(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("expected a number, not a Boolean")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(
            f"{_not_a_number(value)} is not a number this field takes; expected a finite number"
        )
    return value


def _parameter_value(value: Any) -> Any:
    """A ``[parameters]`` value: true/false or a number (NaN and infinities are refused, with
    the parameter's range, by the scenario, which knows the parameter)."""
    if isinstance(value, bool):
        return value
    if isinstance(value, int | float):
        return float(value)
    raise ValueError("expected a number or true/false")


Number = Annotated[float, BeforeValidator(_no_bool)]
"""A float that refuses ``true``/``false``, NaN and infinities."""
ParameterEntry = Annotated[
    bool | Annotated[float, Field(allow_inf_nan=True)], BeforeValidator(_parameter_value)
]
"""A ``[parameters]`` value."""


MAX_STEPS = 10_000_000
"""Largest number of communication steps of a run (end_time / step)."""
MAX_SCENARIO_BYTES = 16 << 20
"""Largest scenario file read (16 MiB; the paper's are 1-2 kB)."""


class _Section(BaseModel):
    # TOML has inf and nan: no field of a scenario takes them
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ScenarioInfo(_Section):
    """``[scenario]``: what the case is."""

    case: str = Field(min_length=1)
    """Paper case id: ``steady``, ``load-5``, ``load+7.5``, ``1.1`` … ``4.2``."""
    description: str = ""
    """Free text."""
    formulation: Literal["deviation", "per-unit"]
    """``deviation`` (sections 3–4, rated 0) or ``per-unit`` (section 5, rated 1)."""
    parameter_set: str = "table1"
    """Named parameter set of ``fmus/physics/parameters.toml``, or a parameter set file
    (``*.toml``, relative to the scenario file; docs/turbine.md)."""
    end_time: Number = Field(gt=0.0)
    """End of the run [s] (the run starts at 0)."""
    stop_at_standstill: bool = False
    """End the run (complete) when the unit comes to rest, omega <= 0: past standstill the
    turbine and oil-film models are out of range (closure laws after full closure)."""

    @field_validator("parameter_set")
    @classmethod
    def _known_set(cls, value: str) -> str:
        if is_parameter_set_file(value):
            try:
                read_parameter_set_file(value)
            except ParameterError as exc:
                raise ValueError(str(exc)) from None
            return value
        names = parameter_set_names()
        if value not in names:
            raise ValueError(
                f"expected one of {', '.join(names)} or a parameter set file (*.toml), got "
                f"{value!r}"
            )
        return value


ADAPTIVE = "adaptive"
"""``[coupling] step = "adaptive"``: error-controlled communication steps."""


def _step_value(value: Any) -> Any:
    """``coupling.step``: a number of seconds > 0, or ``"adaptive"``."""
    if value == ADAPTIVE:
        return value
    if isinstance(value, str):
        raise ValueError(f'expected a valid number (a step in seconds) or "{ADAPTIVE}"')
    value = _no_bool(value)
    if not isinstance(value, int | float):
        raise ValueError(f'expected a valid number (a step in seconds) or "{ADAPTIVE}"')
    if not value > 0.0:
        raise ValueError("Input should be greater than 0")
    return float(value)


class CouplingConfig(_Section):
    """``[coupling]``: communication step and scheme."""

    step: Annotated[float | str, BeforeValidator(_step_value)] = 0.01
    """Communication step Δt [s], or ``"adaptive"``: chosen by the master from the error of
    the exchanged signals (``rtol``, ``atol``, ``min_step``, ``max_step``; docs/coupling.md)."""
    scheme: Literal["jacobi", "gauss-seidel"] = "jacobi"
    """Coupling scheme."""
    order: tuple[BlockName, BlockName, BlockName] | None = None
    """Transfer order (and stepping order for Gauss–Seidel); ``None``: the order of the FMUs'
    declared direct feedthrough (:func:`hydrocosim.cosim.transfer_order`)."""
    extrapolation: Literal["none", "linear"] = "none"
    """Input option: hold values over a step, or extrapolate to the step midpoint."""
    rtol: Number | None = Field(None, gt=0.0)
    """Relative tolerance of the error estimate (adaptive steps; default by the estimate,
    :data:`~hydrocosim.cosim.step_control.DEFAULT_TOLERANCES`)."""
    atol: Number | None = Field(None, gt=0.0)
    """Absolute tolerance of the error estimate, in the signals' units (adaptive steps)."""
    min_step: Number = Field(StepControl.min_step, gt=0.0)
    """Smallest communication step [s] (adaptive steps)."""
    max_step: Number = Field(StepControl.max_step, gt=0.0)
    """Largest communication step [s] (adaptive steps)."""
    error: Literal["inputs", "doubling"] | None = None
    """The error estimate of adaptive steps: ``"inputs"`` (the inputs held over a step against
    the values their sources reached; one sweep a step) or ``"doubling"`` (step doubling;
    three sweeps a step). Default: ``"doubling"`` for a closure law (the turbine answers the
    held opening of a closing law nonlinearly, which the input estimate does not see),
    ``"inputs"`` otherwise (docs/coupling.md)."""

    @field_validator("order")
    @classmethod
    def _permutation(cls, value: tuple[str, ...] | None) -> tuple[str, ...] | None:
        if value is not None and sorted(value) != sorted(BLOCKS):
            raise ValueError(f"expected each of {', '.join(BLOCKS)} once, got {list(value)}")
        return value

    @model_validator(mode="after")
    def _adaptive_fields(self) -> CouplingConfig:
        # a dump of a fixed-step scenario holds the defaults: only other values are refused
        given = [
            f
            for f in ADAPTIVE_FIELDS
            if f in self.model_fields_set and getattr(self, f) != type(self).model_fields[f].default
        ]
        if not self.is_adaptive and given:
            raise ValueError(f'{given[0]}::expected only with step = "{ADAPTIVE}"')
        if self.min_step > self.max_step:
            raise ValueError(
                f"min_step::expected min_step <= max_step = {self.max_step} s, "
                f"got {self.min_step} s"
            )
        return self

    @property
    def is_adaptive(self) -> bool:
        """True for error-controlled steps (``step = "adaptive"``)."""
        return self.step == ADAPTIVE

    @property
    def fixed_step(self) -> float:
        """The fixed step [s] (:class:`ValueError` with adaptive steps)."""
        if isinstance(self.step, str):
            raise ValueError("the communication step is adaptive")
        return float(self.step)

    def step_control(self, error: str = "inputs") -> StepControl | None:
        """The settings of adaptive steps (``error`` where the field is not set), or ``None``
        for a fixed step."""
        if not self.is_adaptive:
            return None
        return StepControl(
            rtol=math.nan if self.rtol is None else self.rtol,
            atol=math.nan if self.atol is None else self.atol,
            min_step=self.min_step,
            max_step=self.max_step,
            error=self.error or error,
        )


ADAPTIVE_FIELDS = ("rtol", "atol", "min_step", "max_step", "error")
"""The ``[coupling]`` fields of adaptive steps."""


class LoadChangeConfig(_Section):
    """One entry of ``load.changes``."""

    time: Number = Field(ge=0.0)
    """Start of the change [s]."""
    value: Number
    """Load torque after the change [pu]."""
    ramp: Number = Field(0.0, ge=0.0)
    """Linear ramp duration [s]; 0 = step."""


class LoadConfig(_Section):
    """``[load]``: load torque m_g (deviation) or M_g (per-unit) schedule [pu]."""

    initial: Number = 0.0
    """Value from t = 0 until the first change [pu]."""
    changes: list[LoadChangeConfig] = []
    """Changes in time order."""

    @model_validator(mode="after")
    def _ordered(self) -> LoadConfig:
        try:
            self.schedule()
        except ValueError as exc:
            raise ValueError(f"changes::{exc}") from None
        return self

    def schedule(self) -> LoadSchedule:
        """The :class:`LoadSchedule` (``ValueError`` if changes overlap)."""
        return LoadSchedule(
            self.initial, tuple(LoadChange(c.time, c.value, c.ramp) for c in self.changes)
        )


class GovernorConfig(_Section):
    """``[governor]``: PID governor, or a prescribed guide-vane closure law."""

    mode: Literal["pid", "law"] = "pid"
    """``pid`` (Eq. 6–7) or ``law`` (section 5: opening prescribed)."""
    law: list[tuple[Number, Number]] | None = None
    """(time [s], opening [pu]) points of the piecewise-linear law; required for ``law``."""

    @model_validator(mode="after")
    def _law_matches_mode(self) -> GovernorConfig:
        if self.mode == "law":
            if not self.law:
                raise ValueError("law::mode = 'law' needs law = [[t0, y0], [t1, y1], ...]")
            try:
                self.closure_law()
            except ValueError as exc:
                raise ValueError(f"law::{exc}") from None
        elif self.law is not None:
            raise ValueError("law::law is only used with mode = 'law'")
        return self

    def closure_law(self) -> ClosureLaw:
        """The :class:`ClosureLaw` (``ValueError`` if times do not increase or openings are
        outside [0, 1])."""
        return ClosureLaw.from_points(self.law or [])


class GuaranteeConfig(_Section):
    """``[guarantee]``: load-rejection guarantee limits (default NB/T 10342-2019)."""

    speed_rise_limit: Number = Field(0.45, gt=0.0)
    """Maximum speed rise, fraction of rated (0.45 = 45 %)."""
    head_rise_limit: Number = Field(0.30, gt=0.0)
    """Maximum head rise, fraction of rated (0.30 = 30 %)."""
    resolution: Number = Field(0.01, ge=0.0)
    """Rises are rounded to this before the comparison (0.01: whole percent, as the limits
    are stated; 0: strict)."""


class MetricsConfig(_Section):
    """``[metrics]``: extra time windows for the rotor amplitudes."""

    windows: dict[str, tuple[Number, Number]] = {}
    """Named windows [start, stop] [s]: the summary gets ``window_<name>_{x,y,radial}_max_mm``
    (Fig. 3: before = [0, 20], during = [20, 42], after = [42, 60])."""

    @field_validator("windows")
    @classmethod
    def _ordered(cls, value: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        for name, (a, b) in value.items():
            if not (0.0 <= a < b):
                raise ValueError(f"window {name!r} needs 0 <= start < stop, got [{a}, {b}]")
        return value


class OutputConfig(_Section):
    """``[output]``: what is recorded."""

    interval: Number | None = Field(None, gt=0.0)
    """Output interval [s], a whole multiple of the step; default: the step."""
    variables: list[str] = []
    """``Block.variable`` outputs to record; default: every FMU output."""

    @field_validator("variables")
    @classmethod
    def _dotted(cls, value: list[str]) -> list[str]:
        seen: set[str] = set()
        for v in value:
            VariableRef.parse(v)
            if v in seen:
                raise ValueError(f"expected each variable once, {v!r} is listed twice")
            seen.add(v)
        return value


FMU_KINDS: tuple[str, ...] = ("pythonfmu", "native")
"""The kinds of FMU hydrocosim builds: pythonfmu (the readable Python reference; the host must
run Python) and native (C, any FMI host)."""
WATERWAYS: tuple[str, ...] = ("rigid", "elastic")
"""Penstock models: the paper's rigid water column, or the elastic penstock (MOC)."""
TURBINES: tuple[str, ...] = ("surface-cluster", "characteristic")
"""Turbine models: the paper's surface cluster (Eq. 2-3, its coefficients catalogue
parameters), or a complete characteristic in Suter form (``[turbine] characteristic``)."""


class FmusConfig(_Section):
    """``[fmus]``: which FMU each block runs.

    Each block takes the FMU that hydrocosim builds of ``kind`` (and ``fmi`` version), unless
    its own entry names a kind or an FMU file (relative to the scenario file).
    """

    kind: Literal["pythonfmu", "native"] = "pythonfmu"
    """Default kind of the built FMUs."""
    fmi: Literal[2, 3] = 2
    """FMI version of the built FMUs."""
    waterway: Literal["rigid", "elastic"] = "rigid"
    """PenstockTurbine model: rigid water column (``PenstockTurbine``) or elastic penstock
    (``ElasticPenstockTurbine``)."""
    turbine: Literal["surface-cluster", "characteristic"] = "surface-cluster"
    """Turbine of the PenstockTurbine block: the surface cluster, or the complete
    characteristic of ``[turbine] characteristic`` (the FMU built with that table)."""
    PenstockTurbine: str | None = Field(None, min_length=1)
    """A kind (``pythonfmu``, ``native``) or an FMU file for this block."""
    GovernorServo: str | None = Field(None, min_length=1)
    """A kind (``pythonfmu``, ``native``) or an FMU file for this block."""
    Shafting: str | None = Field(None, min_length=1)
    """A kind (``pythonfmu``, ``native``) or an FMU file for this block."""

    def entry(self, block: str) -> str | None:
        """The block's own entry (a kind or a file), if any."""
        return getattr(self, block)

    def kind_of(self, block: str) -> str | None:
        """The kind of built FMU the block runs, or ``None`` if it runs a given file."""
        entry = self.entry(block)
        if entry is None:
            return self.kind
        return entry if entry in FMU_KINDS else None

    def files(self) -> dict[str, str]:
        """The blocks given an FMU file, with the file as written."""
        out = {}
        for block in BLOCKS:
            entry = self.entry(block)
            if entry is not None and entry not in FMU_KINDS:
                out[block] = entry
        return out


class TurbineConfig(_Section):
    """``[turbine]``: the characteristic turbine's table (with ``[fmus] turbine =
    "characteristic"``)."""

    characteristic: str | None = Field(None, min_length=1)
    """The complete characteristic in Suter form, a CSV file (relative to the scenario file;
    format: docs/characteristic.md, The table file), read and checked before any FMU starts."""


class PaperValues(_Section):
    """``[paper]``: values the paper reports for the case (for the suite table)."""

    source: str = ""
    """Where in the paper (section, figure)."""
    note: str = ""
    """Remarks on the reading."""
    speed_max: float | None = None
    """Maximum relative speed (formulation's own value, e.g. X = 1.50)."""
    speed_max_time: float | None = None
    """Time of the speed maximum [s]."""
    head_max: float | None = None
    """Maximum relative head (e.g. H = 1.16)."""
    head_max_time: float | None = None
    """Time of the head maximum [s]."""
    rotor_x_max_mm: float | None = None
    """Generator-rotor maximum amplitude, x direction [mm]."""
    rotor_y_max_mm: float | None = None
    """Generator-rotor maximum amplitude, y direction [mm]."""
    runner_x_max_mm: float | None = None
    """Turbine-runner maximum amplitude, x direction [mm]."""
    runner_y_max_mm: float | None = None
    """Turbine-runner maximum amplitude, y direction [mm]."""
    steady_x_mm: float | None = None
    """Rotor amplitude before the load change, x [mm]."""
    steady_y_mm: float | None = None
    """Rotor amplitude before the load change, y [mm]."""
    settled_x_mm: float | None = None
    """Rotor amplitude after the unit settled, x [mm]."""
    settled_y_mm: float | None = None
    """Rotor amplitude after the unit settled, y [mm]."""
    settled_change_x: float | None = None
    """Settled amplitude change relative to steady, x (fraction, −0.141 = −14.1 %)."""
    settled_change_y: float | None = None
    """Settled amplitude change relative to steady, y (fraction)."""
    response_time: float | None = None
    """Response (settling) time after the load change [s]."""
    guarantee_pass: bool | None = None
    """NB/T 10342-2019 verdict (closure laws)."""


class Scenario(_Section):
    """A whole scenario file."""

    scenario: ScenarioInfo
    parameters: dict[str, ParameterEntry] = {}
    """Single-parameter overrides ``NAME = value`` on top of the parameter set; a model or
    FMU parameter with a range (``fmus/physics/parameters.toml``) must lie in it, and
    ``substep`` must not exceed the coupling step."""
    fmus: FmusConfig = FmusConfig()
    """Which FMU each block runs; default: the pythonfmu FMUs built from the sources."""
    coupling: CouplingConfig = CouplingConfig()
    load: LoadConfig = LoadConfig()
    governor: GovernorConfig = GovernorConfig()
    turbine: TurbineConfig = TurbineConfig()
    """The characteristic turbine's table."""
    guarantee: GuaranteeConfig = GuaranteeConfig()
    metrics: MetricsConfig = MetricsConfig()
    output: OutputConfig = OutputConfig()
    paper: PaperValues = PaperValues()

    @model_validator(mode="after")
    def _parameter_ranges(self) -> Scenario:
        ranges = {**fmu_parameters(), **catalogue()}
        for name, value in self.parameters.items():
            p = ranges.get(name)
            if isinstance(value, float) and not math.isfinite(value):
                expected = f"a number in {p.range_text()}" if p else "a finite number"
                raise ValueError(
                    f"parameters.{name}::{_not_a_number(value)} is not a number this field "
                    f"takes; expected {expected}"
                )
            if p is None:
                continue  # another FMU's parameter, or a Boolean one: checked against the FMUs
            if isinstance(value, bool):
                raise ValueError(f"parameters.{name}::expected a number, not a Boolean")
            problem = p.check(value)
            if problem is not None:
                raise ValueError(f"parameters.{name}::{problem}")
        self._check_runner()
        substep = self.parameters.get("substep")
        step = self.coupling.step
        if isinstance(substep, float) and isinstance(step, float) and substep > step * (1 + 1e-12):
            raise ValueError(
                f"parameters.substep::expected a substep no longer than coupling.step = "
                f"{number_text(step)} s, got {number_text(substep)} s"
            )
        from .parameter_checks import parameter_problems

        together = parameter_problems(self)  # what the FMUs would refuse of them together
        if together is not None:
            raise ValueError(f"{together[0]}::{together[1]}")
        return self

    def _check_runner(self) -> None:
        """The turbine's coefficients together (singular or unsteady ones refused, naming the
        parameter: :meth:`SurfaceCluster.problem`), from the set and ``[parameters]``."""
        problem = self.runner().problem(self.scenario.formulation)
        if problem is None:
            return
        for name in problem.involved:  # an override made the relation fail
            if name in self.parameters:
                raise ValueError(f"parameters.{name}::{problem}")
        raise ValueError(f"scenario.parameter_set::{self.scenario.parameter_set}: {problem}")

    def model_values(self, block: str | None = None) -> dict[str, float]:
        """The catalogue values of the run: the parameter set with the numeric
        ``[parameters]`` overrides of catalogue parameters, optionally of one block only."""
        cat = catalogue()
        overrides = {
            k: float(v) for k, v in self.parameters.items() if k in cat and not isinstance(v, bool)
        }
        return parameter_values(self.scenario.parameter_set, overrides, block)

    def runner(self) -> SurfaceCluster:
        """The surface-cluster turbine of the run (its coefficients of Eq. 2), unchecked."""
        return SurfaceCluster.from_mapping(self.model_values("PenstockTurbine"))

    @model_validator(mode="after")
    def _turbine_table(self) -> Scenario:
        characteristic = self.fmus.turbine == "characteristic"
        if characteristic and self.turbine.characteristic is None:
            raise ValueError(
                'turbine.characteristic::fmus.turbine = "characteristic" needs the table: '
                '[turbine] characteristic = "FILE.csv"'
            )
        if not characteristic and self.turbine.characteristic is not None:
            raise ValueError(
                'turbine.characteristic::only used with fmus.turbine = "characteristic"'
            )
        return self

    @model_validator(mode="after")
    def _grid(self) -> Scenario:
        c, end = self.coupling, self.scenario.end_time
        if c.is_adaptive:
            ratio = end / c.min_step
            if not ratio <= MAX_STEPS:  # also catches an overflow to inf
                raise ValueError(
                    f"coupling.min_step::expected at most {MAX_STEPS} steps of min_step up to "
                    f"scenario.end_time = {end} s, got {ratio:.3g}"
                )
            return self
        step = c.fixed_step
        if step > end:
            raise ValueError(
                f"coupling.step::expected a step <= scenario.end_time = {end} s, got {step} s"
            )
        ratio = end / step
        if not ratio <= MAX_STEPS:  # also catches an overflow to inf
            raise ValueError(
                f"coupling.step::expected at most {MAX_STEPS} steps up to "
                f"scenario.end_time = {end} s, got {ratio:.3g} steps of {step} s"
            )
        n = round(ratio)
        if n < 1 or not math.isclose(n * step, end, rel_tol=1e-9):
            raise ValueError(
                f"scenario.end_time::{end} s is not a whole number of coupling steps of {step} s"
            )
        if self.output.interval is not None:
            m = round(self.output.interval / step)
            if m < 1 or not math.isclose(m * step, self.output.interval, rel_tol=1e-9):
                raise ValueError(
                    f"output.interval::{self.output.interval} s is not a whole "
                    f"multiple of coupling.step {step} s"
                )
        return self

    @property
    def output_steps(self) -> int:
        """Output interval in communication steps (1 with adaptive steps: the output
        interval is then a time, :attr:`OutputConfig.interval`)."""
        if self.output.interval is None or self.coupling.is_adaptive:
            return 1
        return round(self.output.interval / self.coupling.fixed_step)

    def step_control(self) -> StepControl | None:
        """The settings of adaptive steps, the error estimate by default step doubling for a
        closure law (:attr:`CouplingConfig.error`); ``None`` for a fixed step."""
        return self.coupling.step_control("doubling" if self.is_closure_law else "inputs")

    @property
    def stops_at_standstill(self) -> bool:
        """The run ends at standstill: ``stop_at_standstill`` with the surface-cluster turbine,
        whose range ends there; never with the characteristic, which holds in all quadrants."""
        return self.scenario.stop_at_standstill and self.fmus.turbine == "surface-cluster"

    @property
    def is_closure_law(self) -> bool:
        """True for a prescribed guide-vane closure (section 5 cases)."""
        return self.governor.mode == "law"

    @property
    def is_load_step(self) -> bool:
        """True for a governed load change (section 4 cases)."""
        return self.governor.mode == "pid" and bool(self.load.changes)

    # -- building scenarios in code ---------------------------------------------------------
    @classmethod
    def read(cls, path: Path | str, **overrides: Any) -> Scenario:
        """The scenario of a TOML file, with dotted ``overrides`` passed as a mapping
        (``Scenario.read(p, **{"coupling.step": 0.005})``)."""
        return load_scenario(path, overrides)

    @classmethod
    def closure_law(
        cls,
        law: Sequence[tuple[float, float]],
        *,
        case: str = "closure",
        parameter_set: str = "fit5",
        end_time: float = 30.0,
        **sections: Any,
    ) -> Scenario:
        """A 100 % load rejection with a prescribed guide-vane closure ``law`` ((time [s],
        opening [pu]) points), per-unit formulation, stopping at standstill, Gauss-Seidel with
        extrapolation at 10 ms (section 5). ``sections`` add or replace whole sections
        (``parameters={"T_w": 1.9}``, ``guarantee={...}``)."""
        data: dict[str, Any] = {
            "scenario": {
                "case": case,
                "formulation": "per-unit",
                "parameter_set": parameter_set,
                "end_time": end_time,
                "stop_at_standstill": True,
            },
            "coupling": {"step": 0.01, "scheme": "gauss-seidel", "extrapolation": "linear"},
            "load": {"initial": 0.0},
            "governor": {"mode": "law", "law": [list(p) for p in law]},
        }
        data.update(sections)
        return validate_scenario(data)

    @classmethod
    def load_step(
        cls,
        change: float,
        *,
        time: float = 20.0,
        case: str | None = None,
        parameter_set: str = "table1",
        end_time: float = 60.0,
        **sections: Any,
    ) -> Scenario:
        """A load change of ``change`` [pu] (−0.05: a 5 % decrease) at ``time`` [s] with the
        PID governor in closed loop, deviation formulation (section 4), Gauss-Seidel with
        extrapolation at 10 ms. ``sections`` add or replace whole sections."""
        data: dict[str, Any] = {
            "scenario": {
                "case": case or f"load{100 * change:+g}",
                "formulation": "deviation",
                "parameter_set": parameter_set,
                "end_time": end_time,
            },
            "coupling": {"step": 0.01, "scheme": "gauss-seidel", "extrapolation": "linear"},
            "load": {"initial": 0.0, "changes": [{"time": time, "value": change}]},
            "governor": {"mode": "pid"},
        }
        data.update(sections)
        return validate_scenario(data)


_FIELD_PATH = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?)*")


def _location(loc: Sequence[Any]) -> str:
    """A pydantic location as a field path; a plant's units counted from 1 (``units[2].load``)."""
    parts: list[str] = []
    for p in loc:
        if isinstance(p, int) and parts and parts[-1] == "units":
            parts[-1] = f"units[{p + 1}]"
        else:
            parts.append(str(p))
    return ".".join(parts)


def _format_error(exc: ValidationError) -> tuple[str, str]:
    # a misspelt field is an unknown one (and, if required, a missing one): name it first
    errors = exc.errors()
    err = min(errors, key=lambda e: e["type"] != "extra_forbidden")
    loc = _location(err["loc"])
    msg = err["msg"].removeprefix("Value error, ")
    field, sep, rest = msg.partition("::")
    if sep and _FIELD_PATH.fullmatch(field):  # a model-level check naming its own field
        msg = rest
        loc = f"{loc}.{field}" if loc else field
    loc = loc or "(file)"
    others = [e for e in errors if e is not err]
    if err["type"] == "extra_forbidden":
        from .hints import close_names, did_you_mean, field_names

        names = field_names(Scenario, err["loc"][:-1])
        msg = "unknown field (not in the schema, see scenarios/README.md)" + did_you_mean(
            str(err["loc"][-1]), names
        )
        meant = {(*err["loc"][:-1], n) for n in close_names(str(err["loc"][-1]), names)}
        others = [e for e in others if not (e["type"] == "missing" and e["loc"] in meant)]
    elif err["type"] == "missing":
        msg = "required field is missing"
    elif "input" in err and not isinstance(err["input"], dict | list):
        msg += f" (got {err['input']!r})"
    more = len(others)
    if more:
        msg += f" (and {more} more error{'s' if more > 1 else ''})"
    return loc, msg


def parse_value(text: str) -> bool | float:
    """Command-line value: ``true``/``false`` or a number (``ValueError`` otherwise)."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    return float(text)


def apply_overrides(data: dict[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Apply dotted overrides (``coupling.step`` = 0.005, ``parameters.T_w`` = 2.0) to the raw
    TOML data, returning a new dict."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    for dotted, value in overrides.items():
        section, _, key = dotted.partition(".")
        if not key:
            raise ValueError(f"override {dotted!r} is not section.field")
        table = out.setdefault(section, {})
        if not isinstance(table, dict):
            raise ValueError(f"override {dotted!r}: {section} is not a table")
        table[key] = value
    return out


class Overrides(dict[str, Any]):
    """Dotted scenario overrides that remember where each came from, so that a bad value is
    blamed on its origin (``command line: --set T_w: ...``) rather than on the scenario file.

    ``origins`` maps a dotted field to (where, field label), e.g. ``("command line",
    "--set T_w")`` or ``("keyword argument", "T_w")``."""

    def __init__(
        self,
        values: Mapping[str, Any] | None = None,
        origins: Mapping[str, tuple[str, str]] | None = None,
    ) -> None:
        super().__init__(values or {})
        self.origins: dict[str, tuple[str, str]] = dict(getattr(values, "origins", {}) or {})
        """Dotted field -> (where, field label)."""
        self.origins.update(origins or {})

    def set(self, key: str, value: Any, where: str, label: str) -> None:
        """Set an override and its origin."""
        self[key] = value
        self.origins[key] = (where, label)


def origins_of(overrides: Mapping[str, Any] | None) -> dict[str, tuple[str, str]]:
    """The origins of the overrides (none for a plain mapping)."""
    return dict(getattr(overrides, "origins", {}) or {})


def blame(exc: ScenarioError, origins: Mapping[str, tuple[str, str]]) -> ScenarioError:
    """``exc`` naming the override its field came from, if it came from one."""
    where = origins.get(exc.field)
    if where is None:
        return exc
    out = ScenarioError(where[0], where[1], exc.expected)  # "command line: --set T_w: ..."
    out.option = where[1]
    out.field = exc.field  # still the dotted field (``parameters.T_w``)
    return out


def validate_scenario(
    data: Mapping[str, Any],
    name: str = "<scenario>",
    origins: Mapping[str, tuple[str, str]] | None = None,
) -> Scenario:
    """A :class:`Scenario` from raw (TOML-like) data; :class:`ScenarioError` naming ``name``
    and the field on any problem (or the override the field came from, per ``origins``)."""
    cls: type[Scenario] = Scenario
    if isinstance(data, Mapping) and ("units" in data or "waterway" in data):
        from .plant_scenario import PlantScenario  # a plant (docs/plant.md)

        cls = PlantScenario
    try:
        return cls.model_validate(data)
    except ValidationError as exc:
        field, msg = _format_error(exc)
        raise blame(ScenarioError(name, field, msg), origins or {}) from None


def with_overrides(
    scenario: Scenario, overrides: Mapping[str, Any] | None, name: str = "<scenario>"
) -> Scenario:
    """``scenario`` with dotted overrides applied (validated again); itself if none."""
    if not overrides:
        return scenario
    try:
        data = apply_overrides(scenario.model_dump(exclude_unset=True), overrides)
    except ValueError as exc:
        raise ScenarioError(name, "(override)", str(exc)) from None
    return validate_scenario(data, name, origins_of(overrides))


ScenarioLike = Scenario | Path | str
"""A scenario file (TOML) or a :class:`Scenario` built in code."""


def resolve_scenario(
    scenario: ScenarioLike, overrides: Mapping[str, Any] | None = None
) -> tuple[Scenario, Path | None]:
    """The validated scenario with ``overrides``, and its file (``None`` for one built in
    code: relative ``[fmus]`` paths are then relative to the current folder)."""
    if isinstance(scenario, Scenario):
        return with_overrides(scenario, overrides), None
    path = Path(scenario)
    return load_scenario(path, overrides), path


def load_scenario(path: Path | str, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Read, override and validate a scenario file; :class:`ScenarioError` on any problem."""
    path = Path(path)
    name = str(path)
    try:  # a FIFO or a device would block or never end: only regular files are read
        mode = path.stat().st_mode
        if not stat.S_ISREG(mode):
            kind = (
                "a folder"
                if stat.S_ISDIR(mode)
                else "a FIFO"
                if stat.S_ISFIFO(mode)
                else "not a regular file"
            )
            raise ScenarioError(
                name, "(file)", f"cannot read: it is {kind}; expected a scenario file"
            )
        if path.stat().st_size > MAX_SCENARIO_BYTES:
            raise ScenarioError(
                name, "(file)", f"expected a scenario file of at most {MAX_SCENARIO_BYTES} bytes"
            )
    except FileNotFoundError:
        raise ScenarioError(name, "(file)", "file does not exist") from None
    except OSError as exc:
        raise ScenarioError(name, "(file)", f"cannot read: {exc}") from None
    try:
        raw = path.read_bytes()
        data = tomllib.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise ScenarioError(name, "(file)", "file does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        from .hints import toml_error

        message = toml_error(raw.decode("utf-8"), exc)
        raise ScenarioError(name, "(syntax)", f"not valid TOML: {message}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(name, "(syntax)", f"not UTF-8 text, as TOML must be: {exc}") from None
    except RecursionError:
        raise ScenarioError(name, "(syntax)", "arrays or tables nested too deeply") from None
    except OSError as exc:
        raise ScenarioError(name, "(file)", f"cannot read: {exc}") from None
    _resolve_set_file(data, path.parent)
    try:
        data = apply_overrides(data, overrides or {})
    except ValueError as exc:
        raise ScenarioError(name, "(override)", str(exc)) from None
    return validate_scenario(data, name, origins_of(overrides))


def _resolve_set_file(data: dict[str, Any], folder: Path) -> None:
    """A parameter set file named in the scenario file is relative to its folder: made
    absolute in place (an override from the command line stays relative to the current
    folder)."""
    units = data.get("units")  # a plant's units may name their own (docs/plant.md)
    tables = [data.get("scenario"), *(units if isinstance(units, list) else [])]
    for info in tables:
        if not isinstance(info, dict):
            continue
        value = info.get("parameter_set")
        if (
            isinstance(value, str)
            and is_parameter_set_file(value)
            and not Path(value).is_absolute()
        ):
            info["parameter_set"] = str((folder / value).absolute())
