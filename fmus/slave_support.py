"""Helpers of the FMI 2.0 shells (``fmus/slaves``, pythonfmu): every variable of a block
registered from its one definition, :func:`hydrocosim.fmus.interface.block_variables`: an
Enumeration as :class:`~hydrocosim.fmus.fmi2_units.EnumerationVariable`, an Integer with its
range, a Real array as its indexed scalars ``name[1]`` ... ``name[size]`` over one list
attribute of the shell (:mod:`hydrocosim.fmus.variables`)."""

from __future__ import annotations

from typing import Any

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, String
from pythonfmu.enums import Fmi2Initial

from .fmi2_units import EnumerationVariable, Fmi2SlaveWithUnits, IntegerWithRange, RealWithUnit
from .interface import DEFAULT_SUBSTEP, FEEDTHROUGH, Variable, block_variables, checked_setter
from .variables import range_attributes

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
    setattr(slave, v.name, list(v.start) if v.size else v.start)
    if v.causality == "input":
        slave.register_variable(
            RealWithUnit(
                v.name, str(v.unit), causality=Fmi2Causality.input, description=v.description
            )
        )
        return
    fixed: dict[str, Any] = {
        "causality": Fmi2Causality.parameter,
        "variability": Fmi2Variability.fixed,
        "description": v.description,
        # a value outside its range is refused (interface.checked_setter)
        "setter": checked_setter(slave, v.name),
    }
    bounds = range_attributes(v)
    if v.size:
        for k, name in enumerate(v.element_names()):
            element = {
                **fixed,
                "getter": lambda k=k: getattr(slave, v.name)[k],
                "setter": checked_setter(slave, v.name, k),
            }
            slave.register_variable(RealWithUnit(name, str(v.unit), bounds, **element))
    elif v.type == "Real":
        slave.register_variable(RealWithUnit(v.name, str(v.unit), bounds, **fixed))
    elif v.type == "Integer":
        slave.register_variable(IntegerWithRange(v.name, bounds, **fixed))
    elif v.type == "Enumeration":
        assert v.enumeration is not None
        slave.register_variable(EnumerationVariable(v.name, v.enumeration, **fixed))
    elif v.type == "String":
        slave.register_variable(String(v.name, **fixed))
    else:
        slave.register_variable(Boolean(v.name, **fixed))


def register_interface(slave: Fmi2SlaveWithUnits, block: str) -> None:
    """Give ``slave`` every variable of ``block`` in value-reference order (an attribute set to
    the start value for each parameter and input, an FMU variable for each; a list attribute
    and one variable per element for an array) and its outputs' direct dependencies
    (:data:`~hydrocosim.fmus.interface.FEEDTHROUGH`)."""
    for v in block_variables(block):
        _register(slave, v)
    slave.feedthrough = dict(FEEDTHROUGH[block])
