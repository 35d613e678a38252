"""The coupling algorithms' common part (:class:`CouplingAlgorithm`): connections resolved to
buffer positions, the transfer of consistent values at a communication point, the input
extrapolation, the error estimate of adaptive steps and the hand-over to the step loop in C
(:mod:`.step_kernel`). The schemes themselves, Jacobi and Gauss-Seidel, and what every step
does are in :mod:`.algorithms`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from ..errors import FMUError
from .connections import Connection, VariableRef
from .manipulators import Manipulator
from .simulator import Simulator, check_outputs_finite

Extrapolation = Literal["none", "linear"]
EXTRAPOLATIONS: tuple[str, ...] = ("none", "linear")

DerivativeOutputs = Mapping[VariableRef, str]
"""Source output -> the name of the output of the same block that is its time derivative
(used for extrapolation where the block has it; otherwise the two-point slope)."""

Pairs = list[tuple[int, Any, int]]
"""(target input position, source output buffer, source output position) of a block's links."""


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


def _checker(sim: Simulator, indices: Sequence[int] | None = None) -> Callable[[float], None]:
    """A check of ``sim``'s outputs at ``indices`` (all of them by default) for NaN/Inf, as
    :func:`check_outputs_finite` but summing only the values just read."""
    if indices is None or sorted(indices) == list(range(len(sim.output_names))):
        return lambda time: check_outputs_finite(sim, time)
    values, where = sim.output_values, tuple(indices)

    def check(time: float) -> None:
        if not math.isfinite(sum([values[i] for i in where])):
            check_outputs_finite(sim, time)

    return check


class CouplingAlgorithm(ABC):
    """Coupling of blocks over a communication step; subclasses define :meth:`do_step`."""

    use_kernel = True
    """Run the step loop in C where every block allows it (:mod:`.step_kernel`); the Python
    loop otherwise (the same results)."""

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
        """The communication step Δt [s] of the next :meth:`do_step`."""
        self.track_inputs = False
        """Keep, for :meth:`input_error`, the inputs at the start of each step and the values
        the blocks held over it (an adaptive execution sets it)."""
        self.event_at_start = False
        """The next step starts at an event (a kink or jump of an input): hold the two-point
        slopes over it (an adaptive execution sets it; :meth:`do_step` clears it)."""
        self._sims: list[Simulator] = []
        self._links: dict[str, list[Link]] = {}
        self._manipulators: list[Manipulator] = []
        self._pre: list[tuple[Callable[[], None], bool]] = []
        self._pre_positions: list[tuple[Simulator, list[int], bool]] = []
        self._transfer_plan: list[tuple[Simulator, Any, Pairs, Callable[[float], None]]] = []
        self._derivative_pairs: dict[str, Pairs] = {}
        self._sizes: dict[str, int] = {}
        self._extrapolation_plan: list[tuple[str, Any, int, Pairs]] = []
        self._judged: dict[str, list[int]] = {}
        self._cur: dict[str, list[float]] = {}
        self._prev: dict[str, list[float]] = {}
        self._used: dict[str, list[float]] = {}
        self._before: dict[str, list[float]] = {}
        self._before_step = 0.0
        self._have_before = False
        self._curve_ok = False
        self._have_prev = False
        self._last_step = 0.0
        self._fresh_reads = False  # outputs read after the last step are still current
        self._kernel: Any = None  # the step loop in C (:mod:`.step_kernel`), where it runs
        self._kernel_tried = False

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
        self._last_step = self.step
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
        read_after = self._outputs_read_after_step()
        # only those outputs: the block's full read later in the pass overwrites the rest
        self._pre = [
            (s.output_reader(sorted(pre[s.name])), pre[s.name] <= read_after.get(s.name, set()))
            for s in self._sims
            if s.name in pre
        ]
        self._pre_positions = [
            (s, sorted(pre[s.name]), pre[s.name] <= read_after.get(s.name, set()))
            for s in self._sims
            if s.name in pre
        ]
        self._kernel, self._kernel_tried = None, False
        self._transfer_plan = [
            (
                s,
                s.input_values,
                [(lk.target_index, lk.source.output_values, lk.source_index) for lk in links],
                _checker(s),
            )
            for s in self._sims
            for links in [self._links[s.name]]
        ]
        self._derivative_pairs = {
            s.name: [
                (lk.target_index, lk.source.output_values, lk.derivative_index)
                for lk in self._links[s.name]
                if lk.derivative_index >= 0
            ]
            for s in self._sims
        }
        self._sizes = {s.name: len(s.input_names) for s in self._sims}
        self._extrapolation_plan = [
            (s.name, s.input_values, self._sizes[s.name], self._derivative_pairs[s.name])
            for s in self._sims
        ]
        driven = {(r.block, r.variable) for m in self._manipulators for r in m.targets}
        self._judged = {
            s.name: [i for i, v in enumerate(s.input_names) if (s.name, v) not in driven]
            for s in self._sims
        }
        self._cur = {s.name: [0.0] * len(s.input_names) for s in self._sims}
        self._prev = {s.name: [0.0] * len(s.input_names) for s in self._sims}
        self._used = {s.name: [0.0] * len(s.input_names) for s in self._sims}
        self._before = dict(self._used)
        self._have_before = False
        self._have_prev = False
        self._fresh_reads = False

    def _outputs_read_after_step(self) -> dict[str, set[int]]:
        """Outputs each block reads right after its step (positions; Gauss-Seidel)."""
        return {}

    # -- the step loop in C ----------------------------------------------------------------
    def _kernel_pre(self) -> list[tuple[Simulator, list[int], bool]]:
        """(block, output positions, read after its step) of every read before a transfer."""
        return self._pre_positions

    def _kernel_sweep(self) -> dict[str, tuple[list[tuple[int, str, int]], list[int]]] | None:
        """Per block: the links from blocks stepped before it and the outputs read after its
        step (Gauss-Seidel), as the kernel's plan takes them."""
        return None

    def _active_kernel(self) -> Any:
        """The kernel's plan, built on first use (the blocks instantiated), or ``None``."""
        if not self._kernel_tried:
            self._kernel_tried = True
            if self.use_kernel and type(self).transfer is CouplingAlgorithm.transfer:
                from .step_kernel import build_plan

                try:
                    self._kernel = build_plan(self, self._kernel_sweep())
                except (OSError, ValueError, TypeError, AttributeError):
                    self._kernel = None  # an adapter the plan cannot describe: Python
                if self._kernel is not None:  # its buffers hold the history from now on
                    for name in self._cur:
                        k = self._kernel
                        k.cur[name][: len(self._cur[name])] = self._cur[name]
                        k.prev[name][: len(self._prev[name])] = self._prev[name]
                        k.before[name][: len(self._before[name])] = self._before[name]
                    self._cur, self._prev = dict(self._kernel.cur), dict(self._kernel.prev)
                    self._used = dict(self._kernel.used)
                    self._before = dict(self._kernel.before)
        return self._kernel

    # -- shared steps ----------------------------------------------------------------------
    def _apply_manipulators(self, time: float) -> None:
        for m in self._manipulators:
            m.apply(time)

    def transfer(self, time: float, before: bool = False) -> None:
        """Make inputs and outputs consistent at communication point ``time`` [s]; with
        ``before``, with the master-driven inputs just before ``time`` (their limits from the
        left: a step that ends on a jump is judged without it)."""
        for m in self._manipulators:
            if before:
                m.apply_before(time)
            else:
                m.apply(time)
        kernel = self._kernel if self._kernel_tried else self._active_kernel()
        if kernel is not None:
            kernel.mark()
            kernel.transfer(time, self._fresh_reads)
            self._fresh_reads = False
            return
        fresh = self._fresh_reads
        for read, covered in self._pre:
            if not (fresh and covered):  # else the values read after the step still hold
                read()
        self._fresh_reads = False
        for sim, inputs, pairs, check in self._transfer_plan:
            for ti, outputs, si in pairs:
                inputs[ti] = outputs[si]
            sim.write_inputs()
            sim.read_outputs()
            check(time)

    def initialize(self, time: float, passes: int | None = None) -> None:
        """Propagate start values in initialisation mode: ``passes`` transfers (default: one
        per block)."""
        for _ in range(passes or len(self._sims)):
            self.transfer(time)

    def restart(self) -> None:
        """The blocks' states were restored to the current communication point: forget the
        outputs read after the step that was undone (the next :meth:`transfer` reads them
        again) and the inputs that step took as the last ones."""
        self._fresh_reads = False

    def history(self) -> tuple[dict[str, list[float]] | None, bool, float]:
        """What the extrapolation remembers of the steps before (for an execution that may
        undo a step: :meth:`set_history`)."""
        if self._kernel is not None:  # kept in the kernel's buffers
            self._kernel.keep_history()
            return None, self._have_prev, self._last_step
        return {k: list(v) for k, v in self._prev.items()}, self._have_prev, self._last_step

    def set_history(self, history: tuple[dict[str, list[float]] | None, bool, float]) -> None:
        """Go back to what :meth:`history` returned."""
        prev, self._have_prev, self._last_step = history
        if self._kernel is not None:
            self._kernel.restore_history()
        elif prev is not None:
            self._prev = {k: list(v) for k, v in prev.items()}

    def save_states(self) -> None:
        """Every block's state now (``Simulator.save_state``; in the kernel where it runs)."""
        kernel = self._kernel
        if kernel is not None and kernel.can_save:
            kernel.save_states()
            return
        for sim in self._sims:
            sim.save_state()

    def restore_states(self) -> None:
        """Every block back to the state :meth:`save_states` kept."""
        kernel = self._kernel
        if kernel is not None and kernel.can_save:
            kernel.restore_states()
            return
        for sim in self._sims:
            sim.restore_state()

    def _start_inputs(self, time: float) -> None:
        """Keep the consistent inputs at ``time`` (the start of the step) in ``_cur``."""
        for sim in self._sims:
            n = self._sizes[sim.name]
            self._cur[sim.name] = sim.input_values[:n]

    def _extrapolate(self, time: float) -> None:
        """Set every input buffer to its value at the midpoint of [time, time + Δt].

        Requires consistent inputs at ``time`` (after :meth:`transfer`); keeps them in
        ``_cur`` and as the previous ones for the next step. An event at ``time``
        (:attr:`event_at_start`) holds the two-point slopes for this step, as a master-driven
        jump does.
        """
        step = self.step
        half = 0.5 * step
        ratio = half / self._last_step  # exactly 0.5 for equal steps
        # a master-driven jump since the last point (a load step) makes every input's slope
        # over the last step meaningless (the derivative kick): hold values for this step
        fresh_start = (
            self.event_at_start
            or not self._have_prev
            or (
                bool(self._manipulators)
                and any(m.jumps_in(time - self._last_step, time) for m in self._manipulators)
            )
        )
        kernel = self._kernel
        if kernel is not None:
            kernel.extrapolate(half, ratio, fresh_start)
            self._have_prev = True
            self._last_step = step
            self._apply_manipulators(time + half)
            return
        cur_all, prev_all = self._cur, self._prev
        for name, inputs, n, derivative_pairs in self._extrapolation_plan:
            cur = inputs[:n]  # a new list of floats (ctypes slice)
            prev = cur if fresh_start else prev_all[name]
            inputs[:n] = [c + (c - p) * ratio for c, p in zip(cur, prev)]  # noqa: B905
            for ti, outputs, di in derivative_pairs:
                inputs[ti] = cur[ti] + outputs[di] * half
            cur_all[name] = prev_all[name] = cur
        self._have_prev = True
        self._last_step = step
        self._apply_manipulators(time + half)

    def _keep_used(self, sim: Simulator) -> None:
        """The inputs ``sim`` holds over the step it takes now (for :meth:`input_error`)."""
        self._used[sim.name] = sim.input_values[: self._sizes[sim.name]]

    def input_error(self, rtol: float, atol: float) -> tuple[float, str]:
        """The largest error of the inputs held over the last step, relative to the
        tolerance, and the input it is at (``Block.input``).

        After the :meth:`transfer` at the step's end. A block that holds an input constant
        over a step integrates with its value ``ū`` instead of the input's true course; the
        error is ``ū`` against the input's mean over the step, estimated from the consistent
        values at the step's ends and at the start of the step before (the parabola through
        the three: (u(t) + u(t+h))/2 − h²·u''/12; after an event, without the curvature):
        zero for an input the extrapolation got right, O(h²) with linear extrapolation, O(h)
        with held inputs. Each input's error is divided by ``atol + rtol·max(|u(t)|,
        |u(t+h)|)``. Inputs driven by the master are exact and not judged. Needs
        :attr:`track_inputs`.
        """
        if self._kernel is not None:
            return self._kernel.input_error(
                rtol, atol, self.step, self._before_step, self._curve_ok
            )
        worst, where = 0.0, ""
        h, p = self.step, self._before_step
        curve = self._curve_ok
        c = h * h / 12.0
        for sim in self._sims:
            name, end = sim.name, sim.input_values
            start, used, before = self._cur[name], self._used[name], self._before[name]
            for i in self._judged[name]:
                a, b = start[i], end[i]
                mean = 0.5 * (a + b)
                if curve:  # minus h²/12 times the second divided difference
                    mean -= c * 2.0 * ((b - a) / h - (a - before[i]) / p) / (h + p)
                ratio = abs(used[i] - mean) / (atol + rtol * max(abs(a), abs(b)))
                if not ratio <= worst:  # also a NaN
                    worst, where = ratio, f"{name}.{sim.input_names[i]}"
        return worst, where

    def exchanged_outputs(self) -> list[tuple[Any, int, str]]:
        """(buffer, position, ``Block.output``) of every output another block takes."""
        seen: dict[tuple[str, int], tuple[Any, int, str]] = {}
        for links in self._links.values():
            for lk in links:
                src = lk.source
                label = f"{src.name}.{src.output_names[lk.source_index]}"
                seen[(src.name, lk.source_index)] = (src.output_values, lk.source_index, label)
        return list(seen.values())

    def accept(self) -> None:
        """The last step is accepted (an adaptive execution calls it): its start values are
        those before the next step, for :meth:`input_error`'s curvature."""
        if self._kernel is not None:
            self._kernel.accept()
        else:
            self._before = {k: list(v) for k, v in self._cur.items()}
        self._before_step = self.step
        self._have_before = True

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
