"""The interface of every FMU of hydrocosim, in one place: the variables of each block (names,
types, causality, units, start values, descriptions, ranges) in value-reference order, the
model descriptions' texts and the declared units.

Read by the pythonfmu shells (FMI 2.0, ``fmus/slaves``), the pythonfmu3 shells (FMI 3.0,
``fmus/slaves3``) and the generator of the native FMUs' model descriptions
(:mod:`hydrocosim.fmus.native.generate`), so that the kinds of FMU of a block cannot drift
apart. Free of pythonfmu, pythonfmu3 and the physics, so that every one of them can import it.

Value references follow this order (pythonfmu numbers variables in registration order): the
catalogue parameters of the block (``parameters.toml``), ``formulation``, ``substep``, the
block's own parameters, the inputs, the outputs; FMI 3.0 adds the independent ``time`` last.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from .version import __version__

#: Default RK4 substep inside every FMU [s] (docs/model.md, Numerical properties: 5 ms is safe
#: for every case).
DEFAULT_SUBSTEP = 5e-3

#: SI base-unit exponents (and factor to SI) of every unit the FMUs declare.
UNITS: dict[str, dict[str, Any]] = {
    "pu": {},
    "1": {},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "deg": {"rad": 1, "factor": math.pi / 180.0},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m2": {"m": 2},
    "m3/s": {"m": 3, "s": -1},
    "s2/m5": {"m": -5, "s": 2},
    "kg": {"kg": 1},
    "A": {"A": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "Pa.s": {"kg": 1, "m": -1, "s": -1},
    "H/m": {"kg": 1, "m": 1, "s": -2, "A": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
}

FORMULATION_DESCRIPTION = (
    "'deviation' (relative deviations, paper sections 3-4, Eq. 8) or "
    "'per-unit' (large-signal per-unit values, section 5, Eq. 28)"
)
SUBSTEP_DESCRIPTION = (
    "Maximum internal RK4 substep; each communication step is split into "
    "equal substeps no larger than this"
)

AUTHOR = "hydrocosim"
"""``author`` of every model description."""
MODEL_VERSION = __version__
"""``version`` of every model description: hydrocosim's."""

DESCRIPTIONS: dict[str, str] = {
    "PenstockTurbine": (
        "Penstock (rigid water column) and surface-cluster turbine of Sun et al.; "
        "inputs speed and guide-vane opening, outputs torque, flow and head"
    ),
    "GovernorServo": (
        "PID governor (u = -k_p x - k_i z - k_d dx/dt) and servomotor "
        "(dy/dt = (u - y)/T_y), or a piecewise-linear guide-vane closure law"
    ),
    "Shafting": (
        "Hydro-generator shafting: lateral rotor/runner motion under damping, rub, "
        "UMP, oil film, hydraulic, blade, pulsation and seal forces, coupled to the "
        "rotation (speed equation) by Lagrange's equations"
    ),
    "ElasticPenstockTurbine": (
        "Elastic penstock by the method of characteristics (N_p reaches, Courant number 1, "
        "steady Darcy friction) fed by a reservoir or a tunnel and surge tank, and the "
        "surface-cluster turbine of Sun et al.; inputs speed and guide-vane opening, outputs "
        "torque, flow and head (the PenstockTurbine interface)"
    ),
    "LoadSchedule": (
        "Load torque schedule for Shafting.load_torque: 'initial' until the first "
        "change, then steps or linear ramps ('changes')"
    ),
}
"""The model description's ``description`` of each model: the three blocks,
``ElasticPenstockTurbine``, the PenstockTurbine block with an elastic waterway, and
``LoadSchedule``, the load torque source of SSP packages (docs/interop.md)."""

DEFAULT_LAW = "0 1; 4 0.7; 20 0"
"""GovernorServo's default closure law: the paper's case 1.1 (fast-slow two-stage closure in
20 s)."""
MODE_DESCRIPTION = (
    "'pid': governor and servo in closed loop; 'law': opening follows "
    "closure_law (governor off, section 5)"
)
LAW_DESCRIPTION = (
    "Guide-vane closure law as 'time opening' points separated by ';' "
    "(time in s increasing, opening per unit in [0, 1]), linear between"
)
ORBIT_DESCRIPTION = "Start on the rated periodic orbit (true) or centred at rest laterally"
SURGE_TANK_DESCRIPTION = (
    "Upstream of the penstock: a headrace tunnel and surge tank (true; L_t, D_t, f_t, A_s, "
    "k_s, z_min, z_max) or a reservoir of constant level (false)"
)
LOAD_INITIAL_DESCRIPTION = "Load torque until the first change [pu]"
LOAD_CHANGES_DESCRIPTION = (
    "Changes as 'time value ramp' separated by ';' (time in s, in order; "
    "value in pu after the change; ramp in s, 0 = step at time)"
)
MOC_STEP_DESCRIPTION = (
    "MOC time step; 0 derives it as L_p/(N_p*a_p); a step given must make the Courant "
    "number a_p*moc_step*N_p/L_p equal to 1"
)

InputSpec = tuple[str, str, float, str]
"""(name, unit, start, description) of an input."""
OutputSpec = tuple[str, str, str]
"""(name, unit, description) of an output."""

INPUTS: dict[str, tuple[InputSpec, ...]] = {
    "PenstockTurbine": (
        ("speed", "pu", 0.0, "Rotational speed: deviation x or per-unit X of rated"),
        ("opening", "pu", 0.0, "Guide-vane opening: deviation y or per-unit Y of rated"),
    ),
    "GovernorServo": (
        ("speed", "pu", 0.0, "Rotational speed: deviation x or per-unit X of rated"),
        ("angular_acceleration", "1/s", 0.0, "Speed rate dx/dt, for the derivative action"),
    ),
    "Shafting": (
        ("torque", "pu", 0.0, "Turbine torque: deviation m_t or per-unit M"),
        ("load_torque", "pu", 0.0, "Load (generator) torque: deviation m_g or per-unit M_g"),
        ("flow", "pu", 0.0, "Turbine flow: deviation q or per-unit Q (hydraulic forces)"),
        ("head", "pu", 0.0, "Turbine head: deviation h or per-unit H (seal, pulsation)"),
    ),
}
INPUTS["ElasticPenstockTurbine"] = INPUTS["PenstockTurbine"]
INPUTS["LoadSchedule"] = ()
"""Inputs of each model, in value-reference order."""

OUTPUTS: dict[str, tuple[OutputSpec, ...]] = {
    "PenstockTurbine": (
        ("torque", "pu", "Turbine torque: deviation m_t or per-unit M of rated"),
        ("flow", "pu", "Turbine flow: deviation q or per-unit Q of rated"),
        ("head", "pu", "Turbine head: deviation h or per-unit H of rated"),
    ),
    "GovernorServo": (
        ("opening", "pu", "Guide-vane opening: deviation y or per-unit Y of rated"),
        (
            "opening_rate",
            "1/s",
            "Opening rate d(opening)/dt: (u - y)/T_y, or the closure law's "
            "slope (for input extrapolation by a master)",
        ),
    ),
    "Shafting": (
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
    ),
}
OUTPUTS["ElasticPenstockTurbine"] = (
    *OUTPUTS["PenstockTurbine"],
    (
        "tank_level",
        "m",
        "Surge tank level above the tailwater (the reservoir level without a surge tank)",
    ),
)
OUTPUTS["LoadSchedule"] = (
    ("load_torque", "pu", "Load torque m_g (deviation) or M_g (per-unit) at the current time"),
)
"""Outputs of each model, in value-reference order."""

CATALOGUE_BLOCKS: dict[str, tuple[str, ...]] = {
    "ElasticPenstockTurbine": ("PenstockTurbine", "ElasticPenstockTurbine"),
}
"""The catalogue blocks whose parameters a model takes, in this order, where they are not just
its own (``parameters.toml`` ``block``): the elastic model takes T_w of PenstockTurbine too."""

FEEDTHROUGH: dict[str, dict[str, tuple[str, ...]]] = {
    "PenstockTurbine": {"torque": ("speed", "opening"), "flow": (), "head": ("speed", "opening")},
    "GovernorServo": {"opening": (), "opening_rate": ("speed", "angular_acceleration")},
    "Shafting": {
        **{name: () for name, _, _ in OUTPUTS["Shafting"]},
        "angular_acceleration": ("torque", "load_torque", "flow", "head"),
        "reaction_torque": ("torque", "load_torque", "flow", "head"),
    },
    # the turbine node's flow answers an opening change at once (a wave), unlike the rigid
    # column's; the tank level is a state
    "ElasticPenstockTurbine": {
        "torque": ("speed", "opening"),
        "flow": ("speed", "opening"),
        "head": ("speed", "opening"),
        "tank_level": (),
    },
    "LoadSchedule": {"load_torque": ()},
}
"""The inputs each output depends on directly (docs/model.md, Causality): an empty tuple is an
output of the states alone. The native FMUs declare it in their ModelStructure; the pythonfmu
ones declare nothing (every output then depends on every input)."""

VariableType = Literal["Real", "Boolean", "String"]
Causality = Literal["parameter", "input", "output"]


@dataclass(frozen=True)
class Variable:
    """One FMU variable of a block, as every kind of FMU of the block declares it."""

    name: str
    """Variable name (also the shells' attribute)."""
    type: VariableType
    """FMI 2.0 type (FMI 3.0: ``Float64`` for ``Real``)."""
    causality: Causality
    """``parameter`` (variability fixed), ``input`` or ``output`` (continuous)."""
    description: str
    """The model description's text."""
    unit: str | None = None
    """Unit of a Real (a key of :data:`UNITS`)."""
    start: float | bool | str | None = None
    """Start value of a parameter or input; ``None`` for outputs (computed)."""
    min: float | None = None
    """Smallest accepted value of a Real parameter (``parameters.toml`` ``min``)."""
    max: float | None = None
    """Largest accepted value of a Real parameter (``parameters.toml`` ``max``)."""
    min_exclusive: bool = False
    """``min`` itself is refused (a mass, a clearance, ``substep``: > 0)."""
    max_exclusive: bool = False
    """``max`` itself is refused."""
    integer: bool = False
    """A count: only whole numbers are accepted (``parameters.toml`` ``integer``)."""


def parameter_names(block: str) -> list[str]:
    """Names of the catalogue parameters of model ``block``, in value-reference order."""
    return [v.name for v in catalogue_variables(block)]


def catalogue_variables(block: str) -> list[Variable]:
    """The catalogue parameters of model ``block`` as variables (those of each of its
    :data:`CATALOGUE_BLOCKS` in turn), with their ranges (keys ``min``, ``max``,
    ``min_exclusive``, ``max_exclusive`` of ``parameters.toml``)."""
    from .physics.parameters import catalogue

    out = []
    owners = CATALOGUE_BLOCKS.get(block, (block,))
    ordered = [p for owner in owners for p in catalogue().values() if p.block == owner]
    for p in ordered:
        out.append(
            Variable(
                p.name,
                "Real",
                "parameter",
                f"{p.description} [{p.unit}; {p.source}]",
                unit=p.unit,
                start=p.value,
                min=p.min,
                max=p.max,
                min_exclusive=p.min_exclusive,
                max_exclusive=p.max_exclusive,
                integer=p.integer,
            )
        )
    return out


def block_parameters(block: str) -> list[Variable]:
    """The parameters of ``block`` beyond the catalogue: ``formulation``, ``substep`` and the
    block's own (GovernorServo: ``mode``, ``closure_law``; Shafting: ``start_on_rated_orbit``;
    ElasticPenstockTurbine: ``surge_tank``, ``moc_step``); LoadSchedule has only its own,
    ``initial`` and ``changes``."""
    if block == "LoadSchedule":
        return [
            Variable("initial", "Real", "parameter", LOAD_INITIAL_DESCRIPTION, "pu", 0.0),
            Variable("changes", "String", "parameter", LOAD_CHANGES_DESCRIPTION, start=""),
        ]
    from .physics.parameters import fmu_parameters

    substep, moc = fmu_parameters()["substep"], fmu_parameters()["moc_step"]
    out = [
        Variable("formulation", "String", "parameter", FORMULATION_DESCRIPTION, start="deviation"),
        Variable(
            "substep",
            "Real",
            "parameter",
            SUBSTEP_DESCRIPTION,
            "s",
            DEFAULT_SUBSTEP,
            min=substep.min,
            max=substep.max,
            min_exclusive=substep.min_exclusive,
            max_exclusive=substep.max_exclusive,
        ),
    ]
    if block == "GovernorServo":
        out += [
            Variable("mode", "String", "parameter", MODE_DESCRIPTION, start="pid"),
            Variable("closure_law", "String", "parameter", LAW_DESCRIPTION, start=DEFAULT_LAW),
        ]
    if block == "Shafting":
        out.append(
            Variable("start_on_rated_orbit", "Boolean", "parameter", ORBIT_DESCRIPTION, start=True)
        )
    if block == "ElasticPenstockTurbine":
        out += [
            Variable("surge_tank", "Boolean", "parameter", SURGE_TANK_DESCRIPTION, start=False),
            Variable(
                "moc_step",
                "Real",
                "parameter",
                MOC_STEP_DESCRIPTION,
                "s",
                0.0,
                min=moc.min,
                max=moc.max,
            ),
        ]
    return out


def block_variables(block: str) -> list[Variable]:
    """Every variable of model ``block`` in value-reference order (FMI 3.0's ``time`` comes
    after)."""
    if block not in DESCRIPTIONS:
        raise ValueError(f"unknown block {block!r}; expected one of {', '.join(DESCRIPTIONS)}")
    return [
        *catalogue_variables(block),
        *block_parameters(block),
        *(Variable(n, "Real", "input", d, u, s) for n, u, s, d in INPUTS[block]),
        *(Variable(n, "Real", "output", d, u) for n, u, d in OUTPUTS[block]),
    ]


STRING_CHOICES: dict[str, tuple[str, ...]] = {
    "formulation": ("deviation", "per-unit"),
    "mode": ("pid", "law"),
}
"""String parameters that take one of a few values."""


def parameter_problem(name: str, value: Any) -> str | None:
    """None if an FMU parameter may take ``value``, else what was expected: the catalogue
    range of a model parameter or ``substep``, the choices of ``formulation`` and ``mode``, a
    parsable ``closure_law``."""
    from .physics.parameters import check_value

    if name in STRING_CHOICES:
        if value not in STRING_CHOICES[name]:
            return f"expected one of {', '.join(STRING_CHOICES[name])}, got {value!r}"
        return None
    if name == "closure_law":
        from .physics.governor import ClosureLaw

        try:
            ClosureLaw.parse(str(value))
        except ValueError as exc:
            return f"expected 'time opening; ...' points: {exc}"
        return None
    return check_value(name, value)


def checked_setter(slave: Any, name: str) -> Callable[[Any], None]:
    """The FMI setter of parameter ``name`` of a shell: a value outside its range is refused,
    logged with status Error and raised. pythonfmu and pythonfmu3 turn the exception into a
    failed set call (status Fatal: the only failing status they give a Python setter), with
    the message in the FMU log, so that another host that sets it directly gets an error,
    never a run on nonsense and never a crash."""

    def set_value(value: Any) -> None:
        problem = parameter_problem(name, value)
        if problem is not None:
            message = f"{type(slave).__name__}: parameter {name} = {value!r} refused: {problem}"
            slave.log_error(message)
            raise ValueError(message)
        setattr(slave, name, value)

    return set_value
