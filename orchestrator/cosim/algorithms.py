"""Coupling algorithms: how the blocks step together at one fixed communication step.

Two sibling schemes share :class:`CouplingAlgorithm`:

* :class:`JacobiAlgorithm` — every block steps over [t_k, t_k + Δt] from the values at t_k.
* :class:`GaussSeidelAlgorithm` — blocks step one after another in ``order``; each sees the
  outputs that the blocks before it produced at t_k + Δt.

Call order (driven by :class:`~hydrocosim.cosim.execution.Execution`)::

    setup(simulators, connections, manipulators, step)     # once, after Simulator.bind
    initialize(t_0)                                          # in initialisation mode
    for k = 0, 1, ...:  transfer(t_k); <observers>; do_step(k, t_k)

``transfer(t)`` makes inputs and outputs consistent at a communication point: manipulators are
applied at t, then, in ``order`` (the dependency order of the direct-feedthrough outputs,
given by the caller), each block gets its inputs from the latest
outputs and its outputs are read back. Blocks whose outputs feed a block earlier in the order
are read once more before that pass. Every read is checked for NaN/Inf.

Input options (``extrapolation``): ``"none"`` holds the values at t_k over the step;
``"linear"`` sets each input to its value extrapolated to the step midpoint t_k + Δt/2 —
inputs whose source output has a derivative output (``derivatives``: the caller's map of
source output → the name of its time derivative) as u + u̇·Δt/2, other inputs as
u_k + (u_k − u_{k−1})/2, master-driven inputs evaluated at the midpoint. With FMUs that hold
inputs constant over a step this gives second-order accuracy in Δt (the first step, with no
history, holds the values). In Gauss–Seidel, inputs from blocks that have already stepped use
the mean of the values at t_k and t_k + Δt, and a block whose outputs are read right after its
step gets its inputs extrapolated to t_k + Δt first (its direct-feedthrough outputs would
otherwise carry the midpoint inputs, an O(Δt) error).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import FMUError
from .connections import Connection, VariableRef
from .manipulators import Manipulator
from .simulator import Simulator

Extrapolation = Literal["none", "linear"]
EXTRAPOLATIONS: tuple[str, ...] = ("none", "linear")

DerivativeOutputs = Mapping[VariableRef, str]
"""Source output -> the name of the output of the same block that is its time derivative
(used for extrapolation where the block has it; otherwise the two-point slope)."""


@dataclass(frozen=True)
class Link:
    """A connection resolved to buffer positions."""

    source: Simulator
    """Block giving the value."""
    source_index: int
    """Position in ``source.outputs``."""
    target: Simulator
    """Block receiving the value."""
    target_index: int
    """Position in ``target.inputs``."""
    derivative_index: int = -1
    """Position of the source's derivative output in ``source.outputs``, or -1."""


def check_outputs_finite(sim: Simulator, time: float) -> None:
    """Raise :class:`FMUError` naming the first NaN/Inf output of ``sim`` at ``time`` [s]."""
    out = sim.outputs
    # the sum is NaN/Inf if any value is; only then look closer (a Python sum of the few
    # values costs a fraction of a numpy reduction)
    if out.size and not math.isfinite(sum(out.tolist())):
        bad = [n for n, v in zip(sim.output_names, out, strict=True) if not np.isfinite(v)]
        if bad:
            raise FMUError(
                sim.name, time, f"output is {out[sim.output_index(bad[0])]}", variable=bad[0]
            )


class CouplingAlgorithm(ABC):
    """Fixed-step coupling of blocks; subclasses define :meth:`do_step`."""

    def __init__(
        self,
        order: Sequence[str],
        extrapolation: Extrapolation = "none",
        derivatives: DerivativeOutputs | None = None,
    ) -> None:
        if extrapolation not in EXTRAPOLATIONS:
            raise ValueError(
                f"extrapolation must be one of {EXTRAPOLATIONS}, got {extrapolation!r}"
            )
        self.order = tuple(order)
        """Block names in transfer (and, for Gauss–Seidel, stepping) order."""
        self.extrapolation: Extrapolation = extrapolation
        """Input option: ``"none"`` or ``"linear"``."""
        self.derivatives: dict[VariableRef, str] = dict(derivatives or {})
        """Source output -> its derivative output (extrapolation with the exchanged slope)."""
        self.step = 0.0
        self._sims: list[Simulator] = []
        self._links: dict[str, list[Link]] = {}
        self._pre_read: list[Simulator] = []
        self._pre_readers: list[Callable[[], None]] = []
        self._manipulators: list[Manipulator] = []
        self._cur: dict[str, np.ndarray] = {}
        self._prev: dict[str, np.ndarray] = {}
        self._tmp: dict[str, np.ndarray] = {}
        self._have_prev = False

    def setup(
        self,
        simulators: Mapping[str, Simulator],
        connections: Sequence[Connection],
        manipulators: Sequence[Manipulator],
        step: float,
    ) -> None:
        """Resolve connections to buffer positions; blocks must already be bound."""
        if sorted(self.order) != sorted(simulators):
            raise ValueError(
                f"order {list(self.order)} must list each block once: {', '.join(simulators)}"
            )
        self.step = float(step)
        self._sims = [simulators[n] for n in self.order]
        self._manipulators = list(manipulators)
        self._links = {n: [] for n in self.order}
        for c in connections:
            src, dst = simulators[c.source.block], simulators[c.target.block]
            deriv = self.derivatives.get(c.source)
            d_index = src.output_index(deriv) if deriv in src.output_names else -1
            self._links[dst.name].append(
                Link(
                    src,
                    src.output_index(c.source.variable),
                    dst,
                    dst.input_index(c.target.variable),
                    d_index,
                )
            )
        position = {n: i for i, n in enumerate(self.order)}
        pre: dict[str, set[int]] = {}  # outputs a block earlier in the order takes
        for links in self._links.values():
            for link in links:
                if position[link.source.name] >= position[link.target.name]:
                    pre.setdefault(link.source.name, set()).add(link.source_index)
        self._pre_read = [s for s in self._sims if s.name in pre]
        # only those outputs: the block's full read later in the pass overwrites the rest
        self._pre_readers = [s.output_reader(sorted(pre[s.name])) for s in self._pre_read]
        for s in self._sims:
            self._cur[s.name] = np.zeros_like(s.inputs)
            self._prev[s.name] = np.zeros_like(s.inputs)
            self._tmp[s.name] = np.zeros_like(s.inputs)
        self._have_prev = False

    # -- shared steps ----------------------------------------------------------------------
    def _apply_manipulators(self, time: float) -> None:
        for m in self._manipulators:
            m.apply(time)

    def transfer(self, time: float) -> None:
        """Make inputs and outputs consistent at communication point ``time`` [s]."""
        self._apply_manipulators(time)
        for read in self._pre_readers:
            read()
        for sim in self._sims:
            inputs = sim.inputs
            for link in self._links[sim.name]:
                inputs[link.target_index] = link.source.outputs[link.source_index]
            sim.write_inputs()
            sim.read_outputs()
            check_outputs_finite(sim, time)

    def initialize(self, time: float, passes: int | None = None) -> None:
        """Propagate start values in initialisation mode: ``passes`` transfers (default: one
        per block)."""
        for _ in range(passes or len(self._sims)):
            self.transfer(time)

    def _extrapolate(self, time: float) -> None:
        """Set every input buffer to its value at the midpoint of [time, time + Δt].

        Requires consistent inputs at ``time`` (after :meth:`transfer`); keeps them in
        ``_cur`` and the previous ones in ``_prev``.
        """
        half = 0.5 * self.step
        # a master-driven jump since the last point (a load step) makes every input's slope
        # over the last step meaningless (the derivative kick): hold values for this step
        fresh_start = not self._have_prev or any(
            m.jumps_in(time - self.step, time) for m in self._manipulators
        )
        for sim in self._sims:
            cur, prev, tmp = self._cur[sim.name], self._prev[sim.name], self._tmp[sim.name]
            np.copyto(cur, sim.inputs)
            if fresh_start:
                np.copyto(prev, cur)
            np.subtract(cur, prev, out=tmp)
            tmp *= 0.5
            np.add(cur, tmp, out=sim.inputs)
            for link in self._links[sim.name]:
                if link.derivative_index >= 0:
                    sim.inputs[link.target_index] = (
                        cur[link.target_index] + link.source.outputs[link.derivative_index] * half
                    )
            np.copyto(prev, cur)
        self._have_prev = True
        self._apply_manipulators(time + half)

    @staticmethod
    def _raise_collected(failures: list[FMUError]) -> None:
        if len(failures) == 1:
            raise failures[0]
        first = failures[0]
        others = "; ".join(str(f) for f in failures[1:])
        raise FMUError(
            first.block,
            first.time,
            f"{first.reason}; also {others}",
            variable=first.variable,
            status=first.status,
        )

    @abstractmethod
    def do_step(self, k: int, time: float) -> None:
        """Advance every block from t_k = ``time`` to t_k + Δt (after :meth:`transfer`)."""


class JacobiAlgorithm(CouplingAlgorithm):
    """All blocks step in parallel over [t_k, t_k + Δt] from the consistent values at t_k.

    On failure every block is still stepped; all failures are collected and raised once.
    """

    def do_step(self, k: int, time: float) -> None:
        if self.extrapolation == "linear":
            self._extrapolate(time)
            for sim in self._sims:
                sim.write_inputs()
        failures: list[FMUError] = []
        for sim in self._sims:
            try:
                sim.do_step(time, self.step)
            except FMUError as exc:
                failures.append(exc)
        if failures:
            self._raise_collected(failures)


class GaussSeidelAlgorithm(CouplingAlgorithm):
    """Blocks step one after another in ``order``; each one's inputs from blocks earlier in
    the order are their fresh outputs at t_k + Δt (read right after they stepped)."""

    def setup(
        self,
        simulators: Mapping[str, Simulator],
        connections: Sequence[Connection],
        manipulators: Sequence[Manipulator],
        step: float,
    ) -> None:
        super().setup(simulators, connections, manipulators, step)
        position = {n: i for i, n in enumerate(self.order)}
        self._fresh: dict[str, list[Link]] = {
            n: [lk for lk in self._links[n] if position[lk.source.name] < position[n]]
            for n in self.order
        }
        consumers = {lk.source.name for links in self._fresh.values() for lk in links}
        self._read_after = {n: n in consumers for n in self.order}
        # read after the step: only the outputs later blocks take (the next transfer reads all)
        self._readers_after = {
            n: simulators[n].output_reader(
                sorted(
                    {
                        lk.source_index
                        for links in self._fresh.values()
                        for lk in links
                        if lk.source.name == n
                    }
                )
            )
            for n in self.order
            if self._read_after[n]
        }

    def do_step(self, k: int, time: float) -> None:
        linear = self.extrapolation == "linear"
        if linear:
            self._extrapolate(time)
        t_next = time + self.step
        for sim in self._sims:
            fresh = self._fresh[sim.name]
            if fresh:
                inputs, cur = sim.inputs, self._cur[sim.name]
                for link in fresh:
                    value = link.source.outputs[link.source_index]
                    inputs[link.target_index] = (
                        0.5 * (cur[link.target_index] + value) if linear else value
                    )
            if fresh or linear:
                sim.write_inputs()
            sim.do_step(time, self.step)
            if self._read_after[sim.name]:
                if linear:
                    # direct-feedthrough outputs read now must see the inputs at t_k + Δt, not
                    # the midpoint values the step used: end = 2·mid − start (else O(Δt))
                    tmp = self._tmp[sim.name]
                    np.multiply(sim.inputs, 2.0, out=tmp)
                    np.subtract(tmp, self._cur[sim.name], out=sim.inputs)
                    sim.write_inputs()
                self._readers_after[sim.name]()
                check_outputs_finite(sim, t_next)


ALGORITHMS: dict[str, type[CouplingAlgorithm]] = {
    "jacobi": JacobiAlgorithm,
    "gauss-seidel": GaussSeidelAlgorithm,
}
"""Coupling schemes by scenario name."""


def make_algorithm(
    scheme: str,
    order: Sequence[str],
    extrapolation: Extrapolation = "none",
    derivatives: DerivativeOutputs | None = None,
) -> CouplingAlgorithm:
    """The coupling algorithm named ``scheme`` (``"jacobi"`` or ``"gauss-seidel"``)."""
    try:
        cls = ALGORITHMS[scheme]
    except KeyError:
        raise ValueError(
            f"unknown coupling scheme {scheme!r}; expected one of {', '.join(ALGORITHMS)}"
        ) from None
    return cls(order, extrapolation, derivatives)
