"""Helpers of the FMI 3.0 shells (``fmus/slaves3``, pythonfmu3): every variable of a block
registered from its one definition (:func:`hydrocosim.fmus.interface.block_variables`), and
the ``UnitDefinitions``.

The same roles as :mod:`.slave_support` and :mod:`.fmi2_units` for pythonfmu 0.7, but
functions instead of a base class: pythonfmu3 finds the slave class by a regular expression on
the source line ``class Name(... Fmi3Slave ...):``, so every shell must name ``Fmi3Slave``
itself among its bases.
"""

from __future__ import annotations

from xml.etree.ElementTree import Element

from pythonfmu3 import (
    Boolean,
    Float64,
    Fmi3Causality,
    Fmi3Slave,
    Fmi3Status,
    Fmi3Variability,
    String,
    Unit,
)

from .interface import UNITS, block_variables, checked_setter

__all__ = ["Float64WithUnit", "Fmi3Logging", "register_interface", "register_units"]


class Float64WithUnit(Float64):
    """pythonfmu3 ``Float64`` with a checked unit and a 17-digit start value (pythonfmu3 writes
    16 digits, which does not round-trip)."""

    def __init__(self, name: str, unit: str, **kwargs):
        if unit not in UNITS:
            raise ValueError(f"variable {name!r}: unit {unit!r} not in fmus.interface.UNITS")
        super().__init__(name, unit=unit, **kwargs)

    def to_xml(self) -> Element:
        node = super().to_xml()
        if self.start is not None:
            node.set("start", repr(float(self.start)))
        return node


class Fmi3Logging:
    """``log_error``/``log_warning`` of the shell cores (:mod:`.shells`) for pythonfmu3."""

    def log_error(self, message: str) -> None:
        """Log ``message`` with status Error."""
        # log() is Fmi3Slave's, the shell's other base class
        self.log(message, Fmi3Status.error)  # type: ignore[attr-defined]

    def log_warning(self, message: str) -> None:
        """Log ``message`` with status Warning."""
        self.log(message, Fmi3Status.warning)  # type: ignore[attr-defined]  # as above


def register_interface(slave: Fmi3Slave, block: str) -> None:
    """Give ``slave`` every variable of ``block`` in value-reference order (an attribute set to
    the start value for each parameter and input); outputs are read through properties of the
    slave class and calculated (no start value). Call :func:`register_units` after it."""
    for v in block_variables(block):
        if v.causality == "output":
            slave.register_variable(
                Float64WithUnit(
                    v.name,
                    str(v.unit),
                    causality=Fmi3Causality.output,
                    variability=Fmi3Variability.continuous,
                    description=v.description,
                )
            )
            continue
        setattr(slave, v.name, v.start)
        if v.causality == "input":
            slave.register_variable(
                Float64WithUnit(
                    v.name,
                    str(v.unit),
                    causality=Fmi3Causality.input,
                    variability=Fmi3Variability.continuous,
                    description=v.description,
                )
            )
            continue
        fixed = {
            "causality": Fmi3Causality.parameter,
            "variability": Fmi3Variability.fixed,
            "description": v.description,
            # a value outside its range is refused (interface.checked_setter)
            "setter": checked_setter(slave, v.name),
        }
        if v.type == "Real":
            slave.register_variable(Float64WithUnit(v.name, str(v.unit), **fixed))
        elif v.type == "String":
            slave.register_variable(String(v.name, **fixed))
        else:
            slave.register_variable(Boolean(v.name, **fixed))


def register_units(slave: Fmi3Slave) -> None:
    """The independent variable ``time`` [s] that FMI 3.0 requires (registered last, so that
    the other value references are those of the FMI 2.0 shell), and ``UnitDefinitions`` for
    every unit the slave's Float64 variables use. Call at the end of ``__init__``."""
    slave.time = 0.0
    slave.register_variable(
        Float64WithUnit(
            "time",
            "s",
            causality=Fmi3Causality.independent,
            variability=Fmi3Variability.continuous,
            description="Simulation time",
        )
    )
    used = sorted({v.unit for v in slave.vars.values() if isinstance(v, Float64WithUnit)})
    units = []
    for name in used:
        spec = dict(UNITS[name])
        factor = spec.pop("factor", 1.0)
        units.append(Unit(name, factor=factor, **spec))
    slave.register_units(units)
