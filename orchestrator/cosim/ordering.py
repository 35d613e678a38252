"""The transfer order of the blocks, from their FMUs' declared direct feedthrough, and the
refusal of an algebraic loop.

An output that depends directly on inputs (FMI 2.0 ``ModelStructure/Outputs/Unknown``, FMI 3.0
``ModelStructure/Output``, attribute ``dependencies``; an output without the attribute depends
on every input, as the standard says) changes when they change at a communication point. The
block whose input takes such an output through a connection must therefore get it after the
source block has its own inputs: the source comes first in the transfer order
(:class:`~hydrocosim.cosim.algorithms.CouplingAlgorithm`). An output of the states alone
(``dependencies=""``) is known before any input is set and constrains nothing.

:func:`transfer_order` sorts the blocks topologically along those constraints (ties keep the
order the caller lists the blocks in). A cycle of direct dependencies through the connections,
output → input → output → ..., is an algebraic loop: no order of one-pass transfers makes the
values consistent, and stepping on would lag one of them by a step without a word. It is
refused with :class:`AlgebraicLoopError`, naming the cycle.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..errors import InvalidConnectionError
from .connections import Connection
from .model import ModelInfo


class AlgebraicLoopError(InvalidConnectionError):
    """The blocks' direct dependencies form a cycle through the connections (exit 2)."""


def output_dependencies(model: ModelInfo) -> dict[str, tuple[str, ...]]:
    """Each output of ``model`` -> the inputs it depends on directly, as declared; every input
    where the FMU declares nothing for it."""
    inputs = tuple(model.names("input"))
    out = {}
    for name in model.names("output"):
        declared = model.dependencies.get(name)
        out[name] = inputs if declared is None else declared
    return out


def _ranked(blocks: Sequence[str], listed: Sequence[str] | None) -> dict[str, int]:
    order = [*(listed or ()), *blocks]
    rank: dict[str, int] = {}
    for name in order:
        rank.setdefault(name, len(rank))
    return rank


def transfer_order(
    models: Mapping[str, ModelInfo],
    connections: Sequence[Connection],
    listed: Sequence[str] | None = None,
) -> list[str]:
    """The blocks of ``models`` in an order in which every block comes after the blocks whose
    direct-feedthrough outputs it takes; among blocks free to go, the one first in ``listed``
    (default: the order of ``models``).

    Raises :class:`AlgebraicLoopError` naming the cycle (``A.u -> A.y -> B.u -> B.y -> A.u``)
    when the dependencies loop, or naming the blocks when they feed each other
    direct-feedthrough outputs in a way no block order serves (no loop of variables, but
    each block of the cycle needs another's output computed from its own inputs first).
    """
    rank = _ranked(list(models), listed)
    deps = {b: output_dependencies(m) for b, m in models.items()}
    after: dict[str, set[str]] = {b: set() for b in models}  # block -> blocks it must follow
    for c in connections:
        src, dst = c.source.block, c.target.block
        if src in models and dst in models and src != dst and deps[src].get(c.source.variable):
            after[dst].add(src)
    done: list[str] = []
    waiting = dict(after)
    while waiting:
        ready = [b for b, before in waiting.items() if before <= set(done)]
        if not ready:
            raise _loop_error(sorted(waiting, key=rank.__getitem__), deps, connections)
        first = min(ready, key=rank.__getitem__)
        done.append(first)
        del waiting[first]
    return done


def _loop_error(
    blocks: list[str], deps: Mapping[str, Mapping[str, tuple[str, ...]]], connections
) -> AlgebraicLoopError:
    cycle = _variable_cycle(blocks, deps, connections)
    if cycle:
        return AlgebraicLoopError(
            "algebraic loop between the FMUs: "
            + " -> ".join(cycle)
            + " (each output depends directly on the input before it, as its FMU's "
            "ModelStructure declares, or on every input where it declares no dependencies; "
            "no transfer order resolves it)"
        )
    feeds = [
        f"{c.source} -> {c.target}"
        for c in connections
        if c.source.block in blocks
        and c.target.block in blocks
        and c.source.block != c.target.block
        and deps[c.source.block].get(c.source.variable)
    ]
    return AlgebraicLoopError(
        f"no transfer order of the blocks {', '.join(blocks)}: each takes a direct-feedthrough "
        f"output of another of them ({'; '.join(feeds)}), so one of them would get a value "
        "one transfer old"
    )


def _variable_cycle(
    blocks: list[str], deps: Mapping[str, Mapping[str, tuple[str, ...]]], connections
) -> list[str]:
    """A cycle ``[a, b, ..., a]`` of ``Block.variable`` names in the graph of connections
    (output -> input) and direct dependencies (input -> output), or ``[]``."""
    edges: dict[str, list[str]] = {}
    for c in connections:
        if c.source.block in blocks and c.target.block in blocks:
            edges.setdefault(str(c.source), []).append(str(c.target))
    for b in blocks:
        for output, inputs in deps[b].items():
            for name in inputs:
                edges.setdefault(f"{b}.{name}", []).append(f"{b}.{output}")
    state: dict[str, int] = {}  # 1: on the current path, 2: finished
    for start in edges:
        if state.get(start):
            continue
        path, stack = [start], [iter(edges.get(start, ()))]
        state[start] = 1
        while stack:
            node = next(stack[-1], None)
            if node is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(node) == 1:
                return [*path[path.index(node) :], node]
            elif not state.get(node):
                state[node] = 1
                path.append(node)
                stack.append(iter(edges.get(node, ())))
    return []
