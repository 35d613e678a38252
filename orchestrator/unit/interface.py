"""The hydropower unit as the generic master sees it: its three blocks, their documented
interface, the signals they exchange and the derivative pairs used for input extrapolation
(docs/model.md, Block partition). The transfer order is not here: the master derives it from
the FMUs' declared direct feedthrough (:func:`hydrocosim.cosim.transfer_order`).

The generic master (:mod:`hydrocosim.cosim`) knows none of these names; the unit's layer hands
them over as data.
"""

from __future__ import annotations

from typing import Final, Literal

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

UNIT_INTERFACE: dict[str, dict[str, tuple[str, str]]] = {
    PENSTOCK_TURBINE: {
        "speed": ("input", "pu"),
        "opening": ("input", "pu"),
        "torque": ("output", "pu"),
        "flow": ("output", "pu"),
        "head": ("output", "pu"),
    },
    GOVERNOR_SERVO: {
        "speed": ("input", "pu"),
        "angular_acceleration": ("input", "1/s"),
        "opening": ("output", "pu"),
    },
    SHAFTING: {
        "torque": ("input", "pu"),
        "load_torque": ("input", "pu"),
        "flow": ("input", "pu"),
        "head": ("input", "pu"),
        "speed": ("output", "pu"),
        "angular_acceleration": ("output", "1/s"),
        "omega": ("output", "rad/s"),
        "x1": ("output", "m"),
        "y1": ("output", "m"),
        "x2": ("output", "m"),
        "y2": ("output", "m"),
    },
}
"""The documented interface of each block (README): variable -> (causality, unit). Besides
the exchanged signals it holds the outputs the metrics and the standstill stop read."""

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


def standstill_stop() -> ThresholdStop:
    """Stop condition: the unit has come to rest, ``Shafting.omega <= 0``.

    The surface-cluster torque of Eq. 28 and the oil film (sigma ~ omega) are written for
    forward rotation, so past standstill the model has left its range (the orbit then grows
    until the seal clearance).
    """
    return ThresholdStop(
        SHAFTING,
        "omega",
        0.0,
        reason="unit at standstill ({ref} = {value:.3g} rad/s) at t = {time:.6g} s",
    )
