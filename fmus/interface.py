"""The interface of every FMU of hydrocosim, in one place: the variables of each block (names,
types, causality, units, start values, descriptions, ranges) in value-reference order, the
model descriptions' texts and the declared units.

Read by the pythonfmu shells (FMI 2.0, ``fmus/slaves``), the pythonfmu3 shells (FMI 3.0,
``fmus/slaves3``) and the generator of the native FMUs' model descriptions
(:mod:`hydrocosim.fmus.native.generate`), so that the kinds of FMU of a block cannot drift
apart. Free of pythonfmu, pythonfmu3 and the physics, so that every one of them can import it.

Value references follow this order (pythonfmu numbers variables in registration order): the
catalogue parameters of the block (``parameters.toml``), ``formulation``, ``substep``, the
block's own parameters, the inputs, the outputs; an array takes one per element, in FMI 3.0
too (:mod:`.variables`); FMI 3.0 adds the independent ``time`` last.

No parameter is a String (the least portable FMI type: tools drop or split String start
values): choices are Enumerations (``formulation``, ``mode``), tables are fixed-size Real
arrays with a count (the closure law, the load schedule), with their limits stated in the model
description (the sizes :data:`~hydrocosim.fmus.tables.LAW_POINTS` and
:data:`~hydrocosim.fmus.tables.LOAD_CHANGES`, :mod:`.tables`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from .tables import DEFAULT_LAW, LAW_POINTS, LOAD_CHANGES
from .variables import Enumeration, Variable, VariableType, value_problem
from .version import __version__

__all__ = ["Enumeration", "Variable"]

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

FORMULATION = Enumeration(
    "Formulation",
    ("deviation", "per_unit"),
    (
        "relative deviations from rated, rated = 0 (paper sections 3-4, Eq. 8)",
        "large-signal per-unit values, rated = 1 (section 5, Eq. 28)",
    ),
    labels=("deviation", "per-unit"),
)
"""The formulation of every block: 1 deviation, 2 per-unit (``hydrocosim.fmus.physics.
formulation``)."""
FORMULATION_DESCRIPTION = "Formulation: 1 deviation (sections 3-4), 2 per-unit (section 5)"
CHOICE: VariableType = "Integer"
"""How the FMUs declare the choices ``formulation`` and ``mode``: Integers standing for the
items of :data:`FORMULATION` and :data:`GOVERNOR_MODE` (range 1 ... number of items), not FMI
Enumerations, which libcosim 0.0.6 and ecos 0.7.2 skip: a package of the FMUs then runs in
every tool tried (docs/interop.md). ``"Enumeration"`` here makes them FMI Enumerations."""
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
        "change, then steps or linear ramps (change_count changes: change_time, change_value, "
        "change_ramp)"
    ),
}
"""The model description's ``description`` of each model: the three blocks,
``ElasticPenstockTurbine``, the PenstockTurbine block with an elastic waterway, and
``LoadSchedule``, the load torque source of SSP packages (docs/interop.md)."""

GOVERNOR_MODE = Enumeration(
    "GovernorMode",
    ("pid", "law"),
    (
        "PID governor and servomotor in closed loop (Eq. 6-7)",
        "the opening follows the closure law, governor off (section 5)",
    ),
)
"""GovernorServo's mode: 1 pid, 2 law."""
MODE_DESCRIPTION = (
    "Mode: 1 pid (governor and servo in closed loop), 2 law (the opening follows the closure "
    "law, governor off, section 5)"
)
LAW_POINTS_DESCRIPTION = (
    f"Number of points of the closure law (1 to {LAW_POINTS}): the first ones of "
    "closure_law_time and closure_law_opening"
)
LAW_TIME_DESCRIPTION = "Closure-law point times, strictly increasing"
LAW_OPENING_DESCRIPTION = (
    "Closure-law point openings in [0, 1] (per unit); the opening is linear between points, "
    "the first before the first point, the last after the last"
)
ORBIT_DESCRIPTION = "Start on the rated periodic orbit (true) or centred at rest laterally"
SURGE_TANK_DESCRIPTION = (
    "Upstream of the penstock: a headrace tunnel and surge tank (true; L_t, D_t, f_t, A_s, "
    "k_s, z_min, z_max) or a reservoir of constant level (false)"
)
LOAD_INITIAL_DESCRIPTION = "Load torque until the first change [pu]"
LOAD_COUNT_DESCRIPTION = (
    f"Number of load changes (0 to {LOAD_CHANGES}): the first ones of change_time, "
    "change_value and change_ramp"
)
LOAD_TIME_DESCRIPTION = "Start of each change, in order, none before the previous ramp ended"
LOAD_VALUE_DESCRIPTION = "Load torque after each change [pu]"
LOAD_RAMP_DESCRIPTION = "Duration of each change's linear ramp; 0 is a step at its time"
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
output of the states alone. Every kind of FMU declares it in its ModelStructure, and the
master orders the blocks by it (:func:`hydrocosim.cosim.transfer_order`)."""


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


def _padded(values: Sequence[float], size: int) -> tuple[float, ...]:
    return tuple(float(v) for v in values) + (0.0,) * (size - len(values))


def block_parameters(block: str) -> list[Variable]:
    """The parameters of ``block`` beyond the catalogue: ``formulation``, ``substep`` and the
    block's own (GovernorServo: ``mode`` and the closure law, ``closure_law_points``,
    ``closure_law_time``, ``closure_law_opening``; Shafting: ``start_on_rated_orbit``;
    ElasticPenstockTurbine: ``surge_tank``, ``moc_step``); LoadSchedule has only its own,
    ``initial`` and the changes ``change_count``, ``change_time``, ``change_value``,
    ``change_ramp``."""
    if block == "LoadSchedule":
        n = LOAD_CHANGES
        return [
            Variable("initial", "Real", "parameter", LOAD_INITIAL_DESCRIPTION, "pu", 0.0),
            Variable(
                "change_count",
                "Integer",
                "parameter",
                LOAD_COUNT_DESCRIPTION,
                start=0,
                min=0,
                max=n,
            ),
            Variable(
                "change_time",
                "Real",
                "parameter",
                LOAD_TIME_DESCRIPTION,
                "s",
                _padded((), n),
                size=n,
            ),
            Variable(
                "change_value",
                "Real",
                "parameter",
                LOAD_VALUE_DESCRIPTION,
                "pu",
                _padded((), n),
                size=n,
            ),
            Variable(
                "change_ramp",
                "Real",
                "parameter",
                LOAD_RAMP_DESCRIPTION,
                "s",
                _padded((), n),
                min=0.0,
                size=n,
            ),
        ]
    from .physics.parameters import fmu_parameters

    substep, moc = fmu_parameters()["substep"], fmu_parameters()["moc_step"]
    out = [
        Variable(
            "formulation",
            CHOICE,
            "parameter",
            FORMULATION_DESCRIPTION,
            start=1,
            enumeration=FORMULATION,
        ),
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
        n = LAW_POINTS
        times, openings = zip(*DEFAULT_LAW, strict=True)
        out += [
            Variable(
                "mode",
                CHOICE,
                "parameter",
                MODE_DESCRIPTION,
                start=1,
                enumeration=GOVERNOR_MODE,
            ),
            Variable(
                "closure_law_points",
                "Integer",
                "parameter",
                LAW_POINTS_DESCRIPTION,
                start=len(DEFAULT_LAW),
                min=1,
                max=n,
            ),
            Variable(
                "closure_law_time",
                "Real",
                "parameter",
                LAW_TIME_DESCRIPTION,
                "s",
                _padded(times, n),
                size=n,
            ),
            Variable(
                "closure_law_opening",
                "Real",
                "parameter",
                LAW_OPENING_DESCRIPTION,
                "pu",
                _padded(openings, n),
                min=0.0,
                max=1.0,
                size=n,
            ),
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


def fmu_parameter(name: str) -> Variable | None:
    """The parameter of the FMUs named ``name`` (``closure_law_opening[3]``: the array) that
    is not a catalogue parameter, or None."""
    base = name.split("[", 1)[0]
    for block in DESCRIPTIONS:
        for v in block_parameters(block):
            if v.name == base:
                return v
    return None


def parameter_problem(name: str, value: Any) -> str | None:
    """None if an FMU parameter may take ``value``, else what was expected: the catalogue
    range of a model parameter or ``substep``, the items of an Enumeration (``formulation``,
    ``mode``), the range of a count or of an array's elements (an opening of the closure law
    in [0, 1]). What the elements say together (times in order) is checked where the table is
    built (:func:`~hydrocosim.fmus.tables.closure_law_of`,
    :func:`~hydrocosim.fmus.tables.load_table_of`)."""
    from .physics.parameters import check_value, fmu_parameters

    v = fmu_parameter(name)
    if v is None or name in fmu_parameters():  # the catalogue's ranges and messages
        return check_value(name, value)
    return value_problem(v, value)


def checked_setter(slave: Any, name: str, index: int | None = None) -> Callable[[Any], None]:
    """The FMI setter of parameter ``name`` of a shell (``index``: of that element of an
    array; an array set whole takes a sequence): a value outside its range is refused, logged
    with status Error and raised. pythonfmu and pythonfmu3 turn the exception into a failed set
    call (status Fatal: the only failing status they give a Python setter), with the message in
    the FMU log, so that another host that sets it directly gets an error, never a run on
    nonsense and never a crash."""
    shown = name if index is None else f"{name}[{index + 1}]"

    def refuse(value: Any, problem: str) -> None:
        message = f"{type(slave).__name__}: parameter {shown} = {value!r} refused: {problem}"
        slave.log_error(message)
        raise ValueError(message)

    def set_value(value: Any) -> None:
        values = list(value) if isinstance(value, Sequence) and not isinstance(value, str) else None
        for x in values if values is not None else [value]:
            problem = parameter_problem(name, x)
            if problem is not None:
                refuse(value, problem)
        if values is not None:
            setattr(slave, name, values)
        elif index is not None:
            getattr(slave, name)[index] = float(value)
        else:
            setattr(slave, name, value)

    return set_value
