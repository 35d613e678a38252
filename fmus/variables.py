"""The kinds of FMU variable the interface definition (:mod:`hydrocosim.fmus.interface`) declares,
and what every kind of FMU does with them alike: Real, Integer (a count), Enumeration (a
choice among named items), Boolean and String scalars, and fixed-size Real arrays.

How each maps onto FMI:

* **Enumeration**: an :class:`Enumeration` type with items 1, 2, ...; FMI 2.0 declares it in
  ``TypeDefinitions/SimpleType/Enumeration`` and the variable as ``<Enumeration
  declaredType=...>`` (get and set as Integer), FMI 3.0 in ``TypeDefinitions/EnumerationType``
  and ``<Enumeration declaredType=...>`` (get and set as Int64). Its range is 1 ... the number
  of items. Not every tool sets one: libcosim 0.0.6 and ecos 0.7.2 skip Enumeration variables
  (docs/interop.md).
* **Integer**: FMI 2.0 ``Integer``, FMI 3.0 ``Int32``, with ``min``/``max`` (a count up to the
  size of the arrays it counts). An Integer may stand for the items of an :class:`Enumeration`
  (``enumeration``: its range is then 1 ... the number of items, its description names them):
  a choice every tool can set.
* **Real array** (``size`` > 0): FMI 3.0 one ``Float64`` with ``<Dimension start=size>``; FMI
  2.0 (no arrays) the indexed scalars ``name[1]`` ... ``name[size]`` of the structured naming
  convention. Every element has the array's unit and range. Value references are those of the
  FMI 2.0 elements in both versions (FMI 3.0: the array's is its first element's, the next
  variable's follows its last), so that the two versions of an FMU share them.

Free of pythonfmu, pythonfmu3 and the physics, so that every kind of FMU can import it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

VariableType = Literal["Real", "Integer", "Enumeration", "Boolean", "String"]
Causality = Literal["parameter", "input", "output"]


@dataclass(frozen=True)
class Enumeration:
    """An FMI enumeration type: named items with the values 1, 2, ... in order."""

    name: str
    """Type name (``declaredType`` of its variables), e.g. ``Formulation``."""
    items: tuple[str, ...]
    """Item names (identifiers), item ``k`` has the value ``k + 1``."""
    descriptions: tuple[str, ...]
    """One description per item."""
    labels: tuple[str, ...] = ()
    """What scenarios and the physics call each item, where not its name (``per-unit`` for
    the item ``per_unit``)."""

    def label(self, value: int) -> str:
        """The label (else the name) of the item of ``value``."""
        return (self.labels or self.items)[int(value) - 1]

    def value(self, label: str) -> int:
        """The value of the item labelled (or named) ``label``; ``ValueError`` naming the
        choices otherwise."""
        for names in (self.labels, self.items):
            if label in names:
                return names.index(label) + 1
        raise ValueError(f"expected one of {', '.join(self.labels or self.items)}, got {label!r}")

    def choices(self) -> str:
        """``1 (deviation), 2 (per-unit)``."""
        return ", ".join(f"{k + 1} ({self.label(k + 1)})" for k in range(len(self.items)))


@dataclass(frozen=True)
class Variable:
    """One FMU variable of a block, as every kind of FMU of the block declares it."""

    name: str
    """Variable name (also the shells' attribute)."""
    type: VariableType
    """FMI 2.0 type (FMI 3.0: ``Float64`` for ``Real``, ``Int32`` for ``Integer``)."""
    causality: Causality
    """``parameter`` (variability fixed), ``input`` or ``output`` (continuous)."""
    description: str
    """The model description's text."""
    unit: str | None = None
    """Unit of a Real (a key of :data:`hydrocosim.fmus.interface.UNITS`)."""
    start: Any = None
    """Start value of a parameter or input (an Enumeration: the item's value; an array: a
    tuple of ``size`` floats); ``None`` for outputs (computed)."""
    min: float | None = None
    """Smallest accepted value of a Real or Integer parameter (each element of an array)."""
    max: float | None = None
    """Largest accepted value of a Real or Integer parameter (each element of an array)."""
    min_exclusive: bool = False
    """``min`` itself is refused (a mass, a clearance, ``substep``: > 0)."""
    max_exclusive: bool = False
    """``max`` itself is refused."""
    enumeration: Enumeration | None = None
    """The type of an Enumeration variable, or the items an Integer stands for."""
    size: int = 0
    """Number of elements of a fixed-size Real array; 0 for a scalar."""
    integer: bool = False
    """A Real that is a count: only whole numbers are accepted (``parameters.toml``
    ``integer``)."""

    def __post_init__(self) -> None:
        if self.type == "Enumeration" and self.enumeration is None:
            raise ValueError(f"variable {self.name!r}: an Enumeration needs its enumeration type")
        if self.enumeration is not None and self.type not in ("Enumeration", "Integer"):
            raise ValueError(f"variable {self.name!r}: only an Integer stands for items")
        if self.size and (self.type != "Real" or self.causality != "parameter"):
            raise ValueError(f"variable {self.name!r}: only Real parameters are arrays")
        if self.size and len(self.start) != self.size:
            raise ValueError(f"variable {self.name!r}: {self.size} start values needed")

    @property
    def bounds(self) -> tuple[float | None, float | None]:
        """(min, max) as the model description states them: those of an Enumeration (or an
        Integer standing for its items) are 1 and the number of items."""
        if self.enumeration is not None:
            return 1, len(self.enumeration.items)
        return self.min, self.max

    @property
    def slots(self) -> int:
        """Value references the variable takes: its size, 1 for a scalar."""
        return self.size or 1

    def element_names(self) -> list[str]:
        """FMI 2.0 names of its scalars: ``name[1]`` ... ``name[size]``, or ``[name]``."""
        if not self.size:
            return [self.name]
        return [f"{self.name}[{i}]" for i in range(1, self.size + 1)]


def range_attributes(v: Variable) -> dict[str, str]:
    """``min``/``max`` as every model description writes them (a Real's shortest round-trip
    form, an Integer's digits); none for an Enumeration (its type bounds it)."""
    if v.type not in ("Real", "Integer"):
        return {}
    text = (lambda x: repr(float(x))) if v.type == "Real" else (lambda x: str(int(x)))
    lo, hi = v.bounds
    bounds = {"min": lo, "max": hi}
    return {k: text(x) for k, x in bounds.items() if x is not None}


def start_text(v: Variable, value: Any) -> str:
    """A start value as the model descriptions write it: ``true``/``false``, an integer's
    digits, a Real's shortest round-trip form, an array's elements separated by spaces."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return " ".join(repr(float(x)) for x in value)
    if v.type == "Real":
        return repr(float(value))
    return str(value)


def value_references(variables: Sequence[Variable]) -> list[int]:
    """The value reference of each variable, in order: an array takes one per element (FMI
    2.0's indexed scalars; FMI 3.0 gives the array its first element's)."""
    out, vr = [], 0
    for v in variables:
        out.append(vr)
        vr += v.slots
    return out


def scalars(variables: Sequence[Variable]) -> list[tuple[str, int, Variable, int]]:
    """FMI 2.0's view: (name, value reference, variable, element index from 0) of every
    scalar, an array's elements one by one."""
    out = []
    for v, vr in zip(variables, value_references(variables), strict=True):
        for k, name in enumerate(v.element_names()):
            out.append((name, vr + k, v, k))
    return out


def _range_text(v: Variable) -> str:
    lo, hi = v.bounds
    a = "(" if v.min_exclusive or lo is None else "["
    b = ")" if v.max_exclusive or hi is None else "]"
    text = f"{a}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{b}"
    return text + (f" {v.unit}" if v.unit not in (None, "1", "pu") else "")


def value_problem(v: Variable, value: Any) -> str | None:
    """None if parameter ``v`` (an element of it, for an array) may take ``value``, else what
    was expected: an Enumeration's values (1 ... number of items), an Integer or a finite Real
    in its range."""
    if v.enumeration is not None:
        n = len(v.enumeration.items)
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= n:
            return f"expected one of {v.enumeration.choices()}, got {value!r}"
        return None
    if v.type == "Integer":
        if isinstance(value, bool) or not isinstance(value, int):
            return f"expected an integer in {_range_text(v)}, got {value!r}"
    elif v.type == "Real":
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"expected a number in {_range_text(v)}, got {value!r}"
        if not math.isfinite(value):
            return f"{value} is not a number this parameter takes; expected a finite number"
        if v.integer and value != math.floor(value):
            return f"expected a whole number in {_range_text(v)}, got {value:g}"
    else:
        return None
    lo, hi = v.bounds
    low = lo is not None and (value <= lo if v.min_exclusive else value < lo)
    high = hi is not None and (value >= hi if v.max_exclusive else value > hi)
    if low or high:
        return f"expected a number in {_range_text(v)}, got {value:g}"
    return None
