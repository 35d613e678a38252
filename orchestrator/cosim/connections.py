"""Connections between blocks, and their checks before a run starts.

A connection sends one real output of a block to one real input of another. Before stepping,
:func:`check_connections` verifies every connection: both ends exist, the source is an output
and the target an input, both are real-valued, the declared units agree, and no input is driven
twice. Each failure names the block, the variable and what was expected; all failures are
collected and raised once as :class:`InvalidConnectionError`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from ..errors import InvalidConnectionError
from .model import ModelInfo


@dataclass(frozen=True)
class VariableRef:
    """A variable of a block: ``Block.variable``."""

    block: str
    """Block (component) name, e.g. ``Mass1``."""
    variable: str
    """Variable name, e.g. ``x``."""

    def __str__(self) -> str:
        return f"{self.block}.{self.variable}"

    @classmethod
    def parse(cls, text: str) -> VariableRef:
        """``"Block.variable"`` → :class:`VariableRef` (``ValueError`` if no dot)."""
        block, sep, variable = text.partition(".")
        if not sep or not block or not variable:
            raise ValueError(f"{text!r} is not of the form Block.variable")
        return cls(block, variable)

    @classmethod
    def parse_among(cls, text: str, blocks: Iterable[str]) -> VariableRef:
        """``"Block.variable"`` → :class:`VariableRef` for block names that may hold dots
        (``"group1.Mass1.x"`` with a block ``group1.Mass1``): the longest of ``blocks`` that
        ``text`` starts with, followed by a dot; :meth:`parse` if none."""
        names = sorted((b for b in blocks if text.startswith(b + ".")), key=len, reverse=True)
        if names and len(text) > len(names[0]) + 1:
            return cls(names[0], text[len(names[0]) + 1 :])
        return cls.parse(text)


@dataclass(frozen=True)
class Connection:
    """Output ``source`` drives input ``target`` at every communication point."""

    source: VariableRef
    """The output that gives the value."""
    target: VariableRef
    """The input that receives it."""

    def __str__(self) -> str:
        return f"{self.source} -> {self.target}"

    @classmethod
    def parse(cls, source: str, target: str) -> Connection:
        """Connection from two ``Block.variable`` strings."""
        return cls(VariableRef.parse(source), VariableRef.parse(target))


def _check_end(
    models: Mapping[str, ModelInfo], ref: VariableRef, causality: str, role: str
) -> tuple[str | None, str | None]:
    """Return (problem, unit) for one end of a connection."""
    model = models.get(ref.block)
    if model is None:
        return (
            f"{role} block {ref.block!r} does not exist; expected one of {', '.join(models)}",
            None,
        )
    var = model.variables.get(ref.variable)
    if var is None:
        choices = model.names(causality)
        return (
            f"{role} {ref} does not exist; expected one of the {causality}s of "
            f"{ref.block}: {', '.join(choices) or '(none)'}",
            None,
        )
    if var.causality != causality:
        return (f"{role} {ref} has causality {var.causality!r}; expected {causality!r}", None)
    if not var.is_real:
        return f"{role} {ref} is of type {var.type}; expected a real variable", None
    return None, var.unit


Interface = Mapping[str, Mapping[str, tuple[str, str]]]
"""A documented interface: block -> variable -> (causality, unit)."""


def check_interface(
    models: Mapping[str, ModelInfo],
    interface: Interface,
    sources: Mapping[str, str] | None = None,
) -> None:
    """Check that every block declares the variables of ``interface``: present, of the
    causality, real-valued, with the unit. ``sources`` (block -> FMU file) names where a block
    came from.
    Raises one :class:`InvalidConnectionError` listing every mismatch ("; "-separated)."""
    problems: list[str] = []
    for block, spec in interface.items():
        model = models.get(block)
        if model is None:
            continue
        src = f" (FMU {sources[block]})" if sources and block in sources else ""
        for name, (causality, unit) in spec.items():
            var = model.variables.get(name)
            if var is None:
                problems.append(
                    f"{block}{src} has no variable {name!r}; expected a real {causality} [{unit}]"
                )
            elif var.causality != causality:
                problems.append(
                    f"{block}.{name}{src} has causality {var.causality!r}; expected {causality!r}"
                )
            elif not var.is_real:
                problems.append(
                    f"{block}.{name}{src} is of type {var.type}; expected a real {causality}"
                )
            elif var.unit != unit:
                problems.append(f"{block}.{name}{src} has unit {var.unit!r}; expected {unit!r}")
    if problems:
        raise InvalidConnectionError("interface mismatch: " + "; ".join(problems))


def check_connections(
    models: Mapping[str, ModelInfo],
    connections: Iterable[Connection],
    driven_inputs: Iterable[VariableRef] = (),
) -> None:
    """Check every connection against the blocks' model descriptions.

    ``driven_inputs`` are inputs set by the master (manipulators); they must exist, be real
    inputs and not also be connected. Raises one :class:`InvalidConnectionError` listing every
    problem ("; "-separated, one clause per problem).
    """
    problems: list[str] = []
    targets: dict[VariableRef, str] = {}
    for conn in connections:
        p_src, u_src = _check_end(models, conn.source, "output", "source")
        p_dst, u_dst = _check_end(models, conn.target, "input", "target")
        problems += [f"connection {conn}: {p}" for p in (p_src, p_dst) if p]
        if not p_src and not p_dst and u_src != u_dst:
            problems.append(
                f"connection {conn}: unit of {conn.source} is {u_src!r} but "
                f"{conn.target} expects {u_dst!r}"
            )
        if conn.target in targets:
            problems.append(
                f"connection {conn}: input {conn.target} is already driven by "
                f"{targets[conn.target]}"
            )
        targets[conn.target] = str(conn.source)
    for ref in driven_inputs:
        problem, _ = _check_end(models, ref, "input", "master-driven input")
        if problem:
            problems.append(problem)
        elif ref in targets:
            problems.append(f"master-driven input {ref} is also connected to {targets[ref]}")
    if problems:
        raise InvalidConnectionError("; ".join(problems))
