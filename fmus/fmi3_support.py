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
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu3 import (
    Boolean,
    Dimension,
    Float64,
    Fmi3Causality,
    Fmi3Slave,
    Fmi3Status,
    Fmi3Variability,
    Int32,
    String,
    Unit,
)
from pythonfmu3 import Enumeration as Fmi3Enumeration

from .interface import FEEDTHROUGH, UNITS, block_variables, checked_setter
from .variables import Enumeration, range_attributes, value_references

__all__ = ["Float64WithUnit", "Fmi3Logging", "register_interface", "register_units"]


class Float64WithUnit(Float64):
    """pythonfmu3 ``Float64`` with a checked unit, its range (``bounds``) and a 17-digit start
    value (pythonfmu3 writes 16 digits, which does not round-trip), an array's elements each."""

    def __init__(self, name: str, unit: str, bounds: Mapping[str, str] | None = None, **kwargs):
        if unit not in UNITS:
            raise ValueError(f"variable {name!r}: unit {unit!r} not in fmus.interface.UNITS")
        super().__init__(name, unit=unit, **kwargs)
        self.bounds = dict(bounds or {})

    def to_xml(self) -> Element:
        node = super().to_xml()
        if self.start is not None:
            values = self.start if self.dimensions else [self.start]
            node.set("start", " ".join(repr(float(x)) for x in values))
        for key, text in self.bounds.items():
            node.set(key, text)
        return node


class Int32WithRange(Int32):
    """pythonfmu3 ``Int32`` with its range (``bounds``)."""

    def __init__(self, name: str, bounds: Mapping[str, str] | None = None, **kwargs):
        super().__init__(name, **kwargs)
        self.bounds = dict(bounds or {})

    def to_xml(self) -> Element:
        node = super().to_xml()
        for key, text in self.bounds.items():
            node.set(key, text)
        return node


class EnumerationScalar(Fmi3Enumeration):
    """pythonfmu3's ``Enumeration`` as its getters and setters expect a variable to be: with
    no dimensions and a size of 1 (pythonfmu3 0.3.4's own fails fmi3GetInt64 and
    fmi3SetInt64, which ask every variable for them)."""

    dimensions: list = []  # noqa: RUF012  # read only, as pythonfmu3's Arrayable

    def size(self, variables: Any) -> int:
        return 1


class EnumerationType:
    """An FMI 3.0 ``EnumerationType`` for pythonfmu3's ``type_definitions`` (its own writes
    no item descriptions)."""

    def __init__(self, enumeration: Enumeration):
        self.enumeration = enumeration
        self.name = enumeration.name

    def to_xml(self) -> Element:
        node = Element("EnumerationType", {"name": self.name})
        e = self.enumeration
        for k, (item, text) in enumerate(zip(e.items, e.descriptions, strict=True), start=1):
            SubElement(node, "Item", {"name": item, "value": str(k), "description": text})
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

    def log_discard(self, message: str) -> None:
        """Log ``message`` with status Discard (category ``logStatusDiscard``)."""
        self.log(message, Fmi3Status.discard)  # type: ignore[attr-defined]  # as below

    def log_warning(self, message: str) -> None:
        """Log ``message`` with status Warning."""
        self.log(message, Fmi3Status.warning)  # type: ignore[attr-defined]  # as above


def _add(slave: Fmi3Slave, var: Any, vr: int, getter: Any, setter: Any = None) -> None:
    """Register ``var`` at value reference ``vr`` (pythonfmu3's ``register_variable`` numbers
    variables 0, 1, ...; an array takes as many as it has elements, so that the value
    references are those of the FMI 2.0 shell, :mod:`.variables`)."""
    var.value_reference = vr
    var.getter, var.setter = getter, setter
    slave.vars[vr] = var


def register_interface(slave: Fmi3Slave, block: str) -> None:
    """Give ``slave`` every variable of ``block`` at its value reference (an attribute set to
    the start value for each parameter and input; a list for an array); outputs are read
    through properties of the slave class and calculated (no start value); the outputs' direct
    dependencies (:data:`~hydrocosim.fmus.interface.FEEDTHROUGH`) go to ``slave.feedthrough``,
    the Enumerations' types to ``type_definitions``. Call :func:`register_units` after it."""
    slave.feedthrough = dict(FEEDTHROUGH[block])
    variables = block_variables(block)
    vrs = value_references(variables)
    slave.value_reference_count = vrs[-1] + variables[-1].slots
    for v, vr in zip(variables, vrs, strict=True):

        def get(name: str = v.name) -> Any:
            return getattr(slave, name)

        if v.causality == "output":
            var = Float64WithUnit(
                v.name,
                str(v.unit),
                causality=Fmi3Causality.output,
                variability=Fmi3Variability.continuous,
                description=v.description,
            )
            _add(slave, var, vr, get)
            continue
        setattr(slave, v.name, list(v.start) if v.size else v.start)
        if v.causality == "input":
            var = Float64WithUnit(
                v.name,
                str(v.unit),
                causality=Fmi3Causality.input,
                variability=Fmi3Variability.continuous,
                description=v.description,
            )
            _add(slave, var, vr, get, lambda x, name=v.name: setattr(slave, name, x))
            continue
        fixed = {
            "causality": Fmi3Causality.parameter,
            "variability": Fmi3Variability.fixed,
            "description": v.description,
        }
        bounds = range_attributes(v)
        if v.type == "Real":
            dims = [Dimension(start=str(v.size))] if v.size else []
            var = Float64WithUnit(v.name, str(v.unit), bounds, dimensions=dims, **fixed)
        elif v.type == "Integer":
            var = Int32WithRange(v.name, bounds, **fixed)
        elif v.type == "Enumeration":
            assert v.enumeration is not None
            slave.type_definitions[v.enumeration.name] = EnumerationType(v.enumeration)
            var = EnumerationScalar(v.name, declared_type=v.enumeration.name, **fixed)
        elif v.type == "String":
            var = String(v.name, **fixed)
        else:
            var = Boolean(v.name, **fixed)
        # a value outside its range is refused (interface.checked_setter)
        _add(slave, var, vr, get, checked_setter(slave, v.name))


def register_units(slave: Fmi3Slave) -> None:
    """The independent variable ``time`` [s] that FMI 3.0 requires (registered last, so that
    the other value references are those of the FMI 2.0 shell), and ``UnitDefinitions`` for
    every unit the slave's Float64 variables use. Call at the end of ``__init__``."""
    slave.time = 0.0
    time = Float64WithUnit(
        "time",
        "s",
        causality=Fmi3Causality.independent,
        variability=Fmi3Variability.continuous,
        description="Simulation time",
    )
    _add(slave, time, slave.value_reference_count, lambda: slave.time)
    used = sorted({v.unit for v in slave.vars.values() if isinstance(v, Float64WithUnit)})
    units = []
    for name in used:
        spec = dict(UNITS[name])
        factor = spec.pop("factor", 1.0)
        units.append(Unit(name, factor=factor, **spec))
    slave.register_units(units)
