"""Coupling algorithms: how the blocks step together over one communication step.

Two sibling schemes share :class:`CouplingAlgorithm`:

* :class:`JacobiAlgorithm` — every block steps over [t_k, t_k + Δt] from the values at t_k.
* :class:`GaussSeidelAlgorithm` — blocks step one after another in ``order``; each sees the
  outputs that the blocks before it produced at t_k + Δt.

Call order (driven by :class:`~hydrocosim.cosim.execution.Execution`)::

    setup(simulators, connections, manipulators, step)     # once, after Simulator.bind
    initialize(t_0)                                          # in initialisation mode
    for k = 0, 1, ...:  transfer(t_k); <observers>; do_step(k, t_k)

The step Δt is :attr:`CouplingAlgorithm.step`; an adaptive execution sets it before each
``do_step`` (and :meth:`~CouplingAlgorithm.restart` after it restored the blocks' states).

``transfer(t)`` makes inputs and outputs consistent at a communication point: manipulators are
applied at t, then, in ``order`` (the dependency order of the direct-feedthrough outputs,
given by the caller), each block gets its inputs from the latest
outputs and its outputs are read back. Blocks whose outputs feed a block earlier in the order
are read once more before that pass (unless those outputs were read right after the block's
Gauss-Seidel step and nothing was sent to it since: the values are the same). Every read is
checked for NaN/Inf.

Input options (``extrapolation``): ``"none"`` holds the values at t_k over the step;
``"linear"`` sets each input to its value extrapolated to the step midpoint t_k + Δt/2 —
inputs whose source output has a derivative output (``derivatives``: the caller's map of
source output → the name of its time derivative) as u + u̇·Δt/2, other inputs as
u_k + (u_k − u_{k−1})·(Δt/2)/Δt_{k−1}, master-driven inputs evaluated at the midpoint. With FMUs
that hold inputs constant over a step this gives second-order accuracy in Δt (the first step,
with no history, holds the values). In Gauss–Seidel, inputs from blocks that have already
stepped use the mean of the values at t_k and t_k + Δt, and a block whose outputs are read right
after its step gets its inputs extrapolated to t_k + Δt first (its direct-feedthrough outputs
would otherwise carry the midpoint inputs, an O(Δt) error).

The arithmetic is on Python floats, one value at a time, through the simulators'
``input_values``/``output_values`` buffers (no numpy on arrays of one to four values).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ..errors import FMUError
from .connections import Connection
from .coupling import (
    EXTRAPOLATIONS,
    CouplingAlgorithm,
    DerivativeOutputs,
    Extrapolation,
    Link,
    Pairs,
    _checker,
)
from .manipulators import Manipulator
from .simulator import Simulator, check_outputs_finite

__all__ = [
    "ALGORITHMS",
    "EXTRAPOLATIONS",
    "CouplingAlgorithm",
    "DerivativeOutputs",
    "Extrapolation",
    "GaussSeidelAlgorithm",
    "JacobiAlgorithm",
    "Link",
    "check_outputs_finite",
    "make_algorithm",
]


class JacobiAlgorithm(CouplingAlgorithm):
    """All blocks step in parallel over [t_k, t_k + Δt] from the consistent values at t_k.

    On failure every block is still stepped; all failures are collected and raised once.
    """

    def do_step(self, k: int, time: float) -> None:
        linear = self.extrapolation == "linear"
        kernel = self._kernel
        if linear:
            self._extrapolate(time)
        elif self.track_inputs:
            if kernel is not None:
                kernel.start_inputs()
            else:
                self._start_inputs(time)
        self._curve_ok = self._have_before and not self.event_at_start
        self.event_at_start = False
        track = self.track_inputs
        failures: list[FMUError] = []
        if kernel is not None:
            failures = kernel.jacobi(time, self.step, linear, track)
            if failures:
                self._raise_collected(failures)
            return
        if linear:
            for sim in self._sims:
                sim.write_inputs()
        for sim in self._sims:
            if track:
                self._keep_used(sim)
            try:
                sim.do_step(time, self.step)
            except FMUError as exc:
                failures.append(exc)
        if failures:
            self._raise_collected(failures)


class GaussSeidelAlgorithm(CouplingAlgorithm):
    """Blocks step one after another in ``order``; each one's inputs from blocks earlier in
    the order are their fresh outputs at t_k + Δt (read right after they stepped)."""

    def _outputs_read_after_step(self) -> dict[str, set[int]]:
        position = {n: i for i, n in enumerate(self.order)}
        out: dict[str, set[int]] = {}
        for target, links in self._links.items():
            for lk in links:
                if position[lk.source.name] < position[target]:
                    out.setdefault(lk.source.name, set()).add(lk.source_index)
        return out

    def setup(
        self,
        simulators: Mapping[str, Simulator],
        connections: Sequence[Connection],
        manipulators: Sequence[Manipulator],
        step: float,
    ) -> None:
        super().setup(simulators, connections, manipulators, step)
        position = {n: i for i, n in enumerate(self.order)}
        fresh = {
            n: [lk for lk in self._links[n] if position[lk.source.name] < position[n]]
            for n in self.order
        }
        # read after the step: only the outputs later blocks take (the next transfer reads all)
        after = self._outputs_read_after_step()
        self._sweep: list[
            tuple[Simulator, str, int, Any, Pairs, Callable[[], None] | None, Any]
        ] = []
        for sim in self._sims:
            name = sim.name
            reader = checker = None
            if name in after:
                reader = simulators[name].output_reader(sorted(after[name]))
                checker = _checker(sim, sorted(after[name]))
            pairs = [
                (lk.target_index, lk.source.output_values, lk.source_index) for lk in fresh[name]
            ]
            n = self._sizes[name]
            self._sweep.append((sim, name, n, sim.input_values, pairs, reader, checker))

    def _kernel_sweep(self) -> dict[str, tuple[list[tuple[int, str, int]], list[int]]] | None:
        position = {n: i for i, n in enumerate(self.order)}
        after = self._outputs_read_after_step()
        return {
            name: (
                [
                    (lk.target_index, lk.source.name, lk.source_index)
                    for lk in self._links[name]
                    if position[lk.source.name] < position[name]
                ],
                sorted(after.get(name, set())),
            )
            for name in self.order
        }

    def do_step(self, k: int, time: float) -> None:
        linear = self.extrapolation == "linear"
        track = self.track_inputs
        kernel = self._kernel
        if linear:
            self._extrapolate(time)
        elif track:
            if kernel is not None:
                kernel.start_inputs()
            else:
                self._start_inputs(time)
        self._curve_ok = self._have_before and not self.event_at_start
        self.event_at_start = False
        step = self.step
        if kernel is not None:
            self._fresh_reads = False
            kernel.gauss_seidel(time, step, linear, track)
            self._fresh_reads = True
            return
        t_next = time + step
        cur_all = self._cur
        self._fresh_reads = False
        for sim, name, n, inputs, pairs, reader, check in self._sweep:
            if pairs:
                if linear:
                    cur = cur_all[name]
                    for ti, outputs, si in pairs:
                        inputs[ti] = 0.5 * (cur[ti] + outputs[si])
                else:
                    for ti, outputs, si in pairs:
                        inputs[ti] = outputs[si]
            if pairs or linear:
                sim.write_inputs()
            if track:
                self._used[name] = inputs[:n]
            sim.do_step(time, step)
            if reader is not None:
                if linear:
                    # direct-feedthrough outputs read now must see the inputs at t_k + Δt, not
                    # the midpoint values the step used: end = 2·mid − start (else O(Δt))
                    cur = cur_all[name]
                    inputs[:n] = [u * 2.0 - c for u, c in zip(inputs[:n], cur)]  # noqa: B905
                    sim.write_inputs()
                reader()
                check(t_next)
        self._fresh_reads = True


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
