"""Units for pythonfmu 0.7: a Real variable with a ``unit`` and a slave that writes
``UnitDefinitions``.

pythonfmu writes neither; rather than editing the XML after the build, the two small subclasses
here add them where pythonfmu builds the model description.
"""

from __future__ import annotations

from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Slave
from pythonfmu.variables import Real

from .interface import UNITS

__all__ = ["UNITS", "Fmi2SlaveWithUnits", "RealWithUnit"]


class RealWithUnit(Real):
    """pythonfmu ``Real`` that also writes ``unit`` on its ``<Real>`` element, and its start
    value with 17 significant digits (pythonfmu writes 16, which does not round-trip)."""

    def __init__(self, name: str, unit: str, **kwargs: Any):
        if unit not in UNITS:
            raise ValueError(f"variable {name!r}: unit {unit!r} not in fmi2_units.UNITS")
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self) -> Element:
        node = super().to_xml()
        real = node.find("Real")
        assert real is not None
        real.set("unit", self.unit)
        if self.start is not None:
            real.set("start", repr(float(self.start)))
        return node


class Fmi2SlaveWithUnits(Fmi2Slave):
    """pythonfmu slave whose model description has ``UnitDefinitions`` for the units used."""

    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        root = super().to_xml(model_options or {})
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
            # FMI 2.0 schema order: CoSimulation, UnitDefinitions, TypeDefinitions, ...
            index = [child.tag for child in root].index("CoSimulation") + 1
            root.insert(index, defs)
        return root
