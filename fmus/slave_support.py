"""Helpers of the FMI 2.0 shells (``fmus/slaves``, pythonfmu): every variable of a block
registered from its one definition, :func:`hydrocosim.fmus.interface.block_variables`."""

from __future__ import annotations

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, String
from pythonfmu.enums import Fmi2Initial

from .fmi2_units import Fmi2SlaveWithUnits, RealWithUnit
from .interface import DEFAULT_SUBSTEP, FEEDTHROUGH, Variable, block_variables, checked_setter

__all__ = ["DEFAULT_SUBSTEP", "register_interface"]


def _register(slave: Fmi2SlaveWithUnits, v: Variable) -> None:
    if v.causality == "output":
        # read through a property of the slave class
        slave.register_variable(
            RealWithUnit(
                v.name,
                str(v.unit),
                causality=Fmi2Causality.output,
                initial=Fmi2Initial.exact,
                description=v.description,
            )
        )
        return
    setattr(slave, v.name, v.start)
    if v.causality == "input":
        slave.register_variable(
            RealWithUnit(
                v.name, str(v.unit), causality=Fmi2Causality.input, description=v.description
            )
        )
        return
    fixed = {
        "causality": Fmi2Causality.parameter,
        "variability": Fmi2Variability.fixed,
        "description": v.description,
        # a value outside its range is refused (interface.checked_setter)
        "setter": checked_setter(slave, v.name),
    }
    if v.type == "Real":
        slave.register_variable(RealWithUnit(v.name, str(v.unit), **fixed))
    elif v.type == "String":
        slave.register_variable(String(v.name, **fixed))
    else:
        slave.register_variable(Boolean(v.name, **fixed))


def register_interface(slave: Fmi2SlaveWithUnits, block: str) -> None:
    """Give ``slave`` every variable of ``block`` in value-reference order (an attribute set to
    the start value for each parameter and input, an FMU variable for each) and its outputs'
    direct dependencies (:data:`~hydrocosim.fmus.interface.FEEDTHROUGH`)."""
    for v in block_variables(block):
        _register(slave, v)
    slave.feedthrough = dict(FEEDTHROUGH[block])
