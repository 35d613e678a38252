"""What pythonfmu 0.7 lacks for the interface definition: a Real with a ``unit`` and a range,
an Integer with a range, an Enumeration variable, and a slave that writes ``UnitDefinitions``,
the Enumerations' ``TypeDefinitions`` and the outputs' direct dependencies.

pythonfmu writes none of them (its ``ModelStructure/Outputs/Unknown`` elements have no
``dependencies``, so every output would depend on every input, and it has no Enumeration);
rather than editing the XML after the build, the small subclasses here add them where
pythonfmu builds the model description.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Integer, Real

from .interface import UNITS
from .variables import Enumeration

__all__ = [
    "UNITS",
    "EnumerationVariable",
    "Fmi2SlaveWithUnits",
    "IntegerWithRange",
    "RealWithUnit",
]


class RealWithUnit(Real):
    """pythonfmu ``Real`` that also writes ``unit`` and the range (``bounds``: ``min``/``max``
    texts) on its ``<Real>`` element, and its start value with 17 significant digits
    (pythonfmu writes 16, which does not round-trip)."""

    def __init__(
        self, name: str, unit: str, bounds: Mapping[str, str] | None = None, **kwargs: Any
    ):
        if unit not in UNITS:
            raise ValueError(f"variable {name!r}: unit {unit!r} not in fmi2_units.UNITS")
        super().__init__(name, **kwargs)
        self.unit = unit
        self.bounds = dict(bounds or {})

    def to_xml(self) -> Element:
        node = super().to_xml()
        real = node.find("Real")
        assert real is not None
        real.set("unit", self.unit)
        if self.start is not None:
            real.set("start", repr(float(self.start)))
        for key, text in self.bounds.items():
            real.set(key, text)
        return node


class IntegerWithRange(Integer):
    """pythonfmu ``Integer`` that also writes its range (``bounds``) on ``<Integer>``."""

    def __init__(self, name: str, bounds: Mapping[str, str] | None = None, **kwargs: Any):
        super().__init__(name, **kwargs)
        self.bounds = dict(bounds or {})

    def to_xml(self) -> Element:
        node = super().to_xml()
        for key, text in self.bounds.items():
            node[0].set(key, text)
        return node


class EnumerationVariable(Integer):
    """An FMI 2.0 Enumeration variable, which pythonfmu lacks: an ``Integer`` to pythonfmu
    (fmi2GetInteger/fmi2SetInteger reach it) written as ``<Enumeration declaredType=...>``
    of the type ``enumeration`` (:class:`Fmi2SlaveWithUnits` writes its ``TypeDefinitions``)."""

    def __init__(self, name: str, enumeration: Enumeration, **kwargs: Any):
        super().__init__(name, **kwargs)
        self.enumeration = enumeration

    def to_xml(self) -> Element:
        node = super().to_xml()
        typed = node[0]
        typed.tag = "Enumeration"
        typed.set("declaredType", self.enumeration.name)
        return node


def type_definitions(enumerations: list[Enumeration]) -> Element:
    """FMI 2.0 ``TypeDefinitions`` of ``enumerations``: a ``SimpleType`` with an ``Enumeration``
    of items 1, 2, ... each."""
    defs = Element("TypeDefinitions")
    for e in enumerations:
        items = SubElement(SubElement(defs, "SimpleType", {"name": e.name}), "Enumeration")
        for k, (item, text) in enumerate(zip(e.items, e.descriptions, strict=True), start=1):
            SubElement(items, "Item", {"name": item, "value": str(k), "description": text})
    return defs


class Fmi2SlaveWithUnits(Fmi2Slave):
    """pythonfmu slave whose model description has ``UnitDefinitions`` for the units used and
    the ``dependencies`` of each output in :attr:`feedthrough`.

    It also gets and sets reals without pythonfmu's per-variable type check on every call (the
    check is made once per variable): the same values, and pythonfmu's own error for a variable
    that is not a settable Real.
    """

    feedthrough: Mapping[str, tuple[str, ...]] = MappingProxyType({})
    """Output name -> the inputs it depends on directly (``()``: the states alone), written as
    the output's ``dependencies`` in ``ModelStructure``; an output not listed gets none (it
    then depends on every input)."""

    def log_error(self, message: str) -> None:
        """Log ``message`` with status Error (it reaches the master's logger)."""
        self.log(message, Fmi2Status.error)

    def log_discard(self, message: str) -> None:
        """Log ``message`` with status Discard (category ``logStatusDiscard``)."""
        self.log(message, Fmi2Status.discard)

    def log_warning(self, message: str) -> None:
        """Log ``message`` with status Warning."""
        self.log(message, Fmi2Status.warning)

    def register_variable(self, var: Any, nested: bool = True) -> None:
        super().register_variable(var, nested)
        self.__dict__.pop("_real_getters", None)
        self.__dict__.pop("_real_setters", None)

    def _index_reals(self) -> None:
        reals = {vr: v for vr, v in self.vars.items() if isinstance(v, Real)}
        self._real_getters = {vr: v.getter for vr, v in reals.items() if v.getter is not None}
        self._real_setters = {vr: v.setter for vr, v in reals.items() if v.setter is not None}

    def get_real(self, vrs: list[int]) -> list[float]:
        try:
            getters = self._real_getters
        except AttributeError:
            self._index_reals()
            getters = self._real_getters
        try:
            return [float(getters[vr]()) for vr in vrs]
        except KeyError:  # not a Real: pythonfmu's error (a getter's own KeyError recurs there)
            return super().get_real(vrs)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        try:
            setters = self._real_setters
        except AttributeError:
            self._index_reals()
            setters = self._real_setters
        try:
            calls = [setters[vr] for vr in vrs]
        except KeyError:  # not a settable Real: pythonfmu's error
            super().set_real(vrs, values)
            return
        for set_value, value in zip(calls, values, strict=False):  # as pythonfmu
            set_value(value)

    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        root = super().to_xml(model_options or {})
        write_dependencies(root, [v.name for v in self.vars.values()], self.feedthrough)
        # FMI 2.0 schema order: CoSimulation, UnitDefinitions, TypeDefinitions, ...
        index = [child.tag for child in root].index("CoSimulation") + 1
        enumerations = {
            v.enumeration.name: v.enumeration
            for v in self.vars.values()
            if isinstance(v, EnumerationVariable)
        }
        if enumerations:
            root.insert(index, type_definitions(list(enumerations.values())))
        used = sorted({v.unit for v in self.vars.values() if isinstance(v, RealWithUnit)})
        if used:
            defs = Element("UnitDefinitions")
            for name in used:
                unit = SubElement(defs, "Unit", {"name": name})
                exponents = {k: v for k, v in UNITS[name].items() if k != "factor"}
                attrib = {k: str(v) for k, v in exponents.items()}
                if "factor" in UNITS[name]:
                    attrib["factor"] = f"{UNITS[name]['factor']:.17g}"
                SubElement(unit, "BaseUnit", attrib)
            root.insert(index, defs)
        return root


def write_dependencies(
    root: Element, names: list[str], feedthrough: Mapping[str, tuple[str, ...]]
) -> None:
    """Set ``dependencies`` (1-based indices of the inputs) on each ``ModelStructure/Outputs/
    Unknown`` of an FMI 2.0 model description whose output ``feedthrough`` lists; ``names``
    are the variables in ``ModelVariables`` order."""
    index = {name: i + 1 for i, name in enumerate(names)}
    for unknown in root.iterfind("ModelStructure/Outputs/Unknown"):
        output = names[int(unknown.get("index", "0")) - 1]
        if output in feedthrough:
            unknown.set("dependencies", " ".join(str(index[n]) for n in feedthrough[output]))
