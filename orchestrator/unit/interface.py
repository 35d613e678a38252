"""The hydropower unit as the generic master sees it: its three blocks, their documented
interface, the signals they exchange and the derivative pairs used for input extrapolation
(docs/model.md, Block partition). The transfer order is not here: the master derives it from
the FMUs' declared direct feedthrough (:func:`hydrocosim.cosim.transfer_order`).

The generic master (:mod:`hydrocosim.cosim`) knows none of these names; the unit's layer hands
them over as data.
"""

from __future__ import annotations

from typing import Final, Literal

from hydrocosim.fmus import interface as fmu_interface

from ..cosim.connections import Connection, VariableRef
from ..cosim.stopping import ThresholdStop

BlockName = Literal["PenstockTurbine", "GovernorServo", "Shafting"]
"""The name of one of the unit's three blocks."""
PENSTOCK_TURBINE: Final = "PenstockTurbine"
GOVERNOR_SERVO: Final = "GovernorServo"
SHAFTING: Final = "Shafting"
BLOCKS: tuple[str, str, str] = (PENSTOCK_TURBINE, GOVERNOR_SERVO, SHAFTING)
"""The three blocks of the hydropower unit (docs/model.md, Block partition)."""

LOAD_TORQUE_INPUT = (SHAFTING, "load_torque")
"""The master-driven input: load torque m_g (deviation) or M_g (per-unit) [pu]."""

REQUIRED_VARIABLES: dict[str, tuple[str, ...]] = {
    PENSTOCK_TURBINE: ("speed", "opening", "torque", "flow", "head"),
    GOVERNOR_SERVO: ("speed", "angular_acceleration", "opening"),
    SHAFTING: (
        "torque",
        "load_torque",
        "flow",
        "head",
        "speed",
        "angular_acceleration",
        "omega",
        "x1",
        "y1",
        "x2",
        "y2",
    ),
}
"""The variables an FMU of each block must have (a foreign FMU too): the exchanged signals
and the outputs the metrics and the standstill stop read."""


def _declared(block: str) -> dict[str, tuple[str, str]]:
    """Variable -> (causality, unit) of the inputs and outputs hydrocosim's FMUs of ``block``
    declare (:mod:`hydrocosim.fmus.interface`)."""
    return {
        **{name: ("input", unit) for name, unit, *_ in fmu_interface.INPUTS[block]},
        **{name: ("output", unit) for name, unit, _ in fmu_interface.OUTPUTS[block]},
    }


UNIT_INTERFACE: dict[str, dict[str, tuple[str, str]]] = {
    block: {name: _declared(block)[name] for name in names}
    for block, names in REQUIRED_VARIABLES.items()
}
"""The documented interface of each block: variable -> (causality, unit) of
:data:`REQUIRED_VARIABLES`, as hydrocosim's FMUs declare them (:mod:`hydrocosim.fmus.interface`)."""

DERIVATIVE_OUTPUTS: dict[VariableRef, str] = {
    VariableRef(SHAFTING, "speed"): "angular_acceleration",
    VariableRef(GOVERNOR_SERVO, "opening"): "opening_rate",
}
"""Outputs whose time derivative the source block also outputs, for input extrapolation:
speed [pu] -> angular_acceleration [1/s] (dx/dt of the relative speed), opening [pu] ->
opening_rate [1/s] (used when the FMU has it; a foreign FMU without it gets the two-point
slope)."""


def unit_connections() -> list[Connection]:
    """The exchanged signals of the hydropower unit (docs/model.md, Blocks).

    Shafting.speed → PenstockTurbine.speed and GovernorServo.speed; Shafting.angular_acceleration
    → GovernorServo.angular_acceleration; GovernorServo.opening → PenstockTurbine.opening;
    PenstockTurbine.torque/flow/head → Shafting.torque/flow/head. The load torque
    (Shafting.load_torque) is driven by the master (:mod:`.loads`).
    """
    pairs = [
        ("Shafting.speed", "PenstockTurbine.speed"),
        ("GovernorServo.opening", "PenstockTurbine.opening"),
        ("PenstockTurbine.torque", "Shafting.torque"),
        ("PenstockTurbine.flow", "Shafting.flow"),
        ("PenstockTurbine.head", "Shafting.head"),
        ("Shafting.speed", "GovernorServo.speed"),
        ("Shafting.angular_acceleration", "GovernorServo.angular_acceleration"),
    ]
    return [Connection.parse(s, t) for s, t in pairs]


def standstill_stop(block: str = SHAFTING) -> ThresholdStop:
    """Stop condition: the unit has come to rest, ``Shafting.omega <= 0`` (``block``: the
    Shafting's name, ``unit1.Shafting`` in a plant).

    The surface-cluster torque of Eq. 28 and the oil film (sigma ~ omega) are written for
    forward rotation, so past standstill the model has left its range (the orbit then grows
    until the seal clearance).
    """
    return ThresholdStop(
        block,
        "omega",
        0.0,
        reason="unit at standstill ({ref} = {value:.3g} rad/s) at t = {time:.6g} s",
    )
