"""Helpers of the FMI 3.0 shells (``fmus/slaves3``, pythonfmu3): every variable of a block
registered from its one definition (:func:`hydrocosim.fmus.interface.block_variables`), the
``UnitDefinitions`` and the outputs' direct dependencies in ``ModelStructure`` (pythonfmu3
writes ``Output`` and ``InitialUnknown`` without ``dependencies``: every output would depend
on every input).

The same roles as :mod:`.slave_support` and :mod:`.fmi2_units` for pythonfmu 0.7, but
functions instead of a base class: pythonfmu3 finds the slave class by a regular expression on
the source line ``class Name(... Fmi3Slave ...):``, so every shell must name ``Fmi3Slave``
itself among its bases.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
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

from .interface import FEEDTHROUGH, UNITS, block_variables, checked_setter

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
    """What the shells add to pythonfmu3's ``Fmi3Slave``: ``log_error``/``log_warning`` of the
    shell cores (:mod:`.shells`), and the ``dependencies`` of every ``Output`` and
    ``InitialUnknown`` of the model description (from :attr:`feedthrough`)."""

    feedthrough: Mapping[str, tuple[str, ...]] = MappingProxyType({})
    """Output name -> the inputs it depends on directly (``()``: the states alone); set by
    :func:`register_interface`."""

    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        # to_xml and vars are Fmi3Slave's, the shell's other base class
        root = super().to_xml(model_options or {})  # type: ignore[misc]
        variables = self.vars.values()  # type: ignore[attr-defined]
        names = {v.value_reference: v.name for v in variables}
        vrs = {v.name: v.value_reference for v in variables}
        # in initialisation mode an output depends on the parameters and the start time too
        knowns = [v.value_reference for v in variables if v.causality == Fmi3Causality.parameter]
        knowns += [v.value_reference for v in variables if v.causality == Fmi3Causality.independent]
        for tag in ("Output", "InitialUnknown"):
            for unknown in root.iterfind(f"ModelStructure/{tag}"):
                output = names[int(unknown.get("valueReference", "-1"))]
                if output in self.feedthrough:
                    deps = [vrs[n] for n in self.feedthrough[output]]
                    deps += knowns if tag == "InitialUnknown" else []
                    unknown.set("dependencies", " ".join(str(vr) for vr in sorted(deps)))
        return root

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
    slave class and calculated (no start value); the outputs' direct dependencies
    (:data:`~hydrocosim.fmus.interface.FEEDTHROUGH`) go to ``slave.feedthrough``. Call
    :func:`register_units` after it."""
    slave.feedthrough = dict(FEEDTHROUGH[block])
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
