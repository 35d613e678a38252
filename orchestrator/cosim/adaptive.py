"""The stepping loop of error-controlled communication steps (docs/coupling.md).

At each accepted communication point t every block's state is saved (``Simulator.save_state``:
``fmi2GetFMUstate``/``fmi3GetFMUState``), the coupling algorithm steps all blocks by h, and
the inputs are made consistent at t + h (``transfer``). The error of the step is, by
``StepControl.error``, the algorithm's input error (each input held over the step against the
course of the values the neighbours reached, relative to ``atol + rtol·|u|``), or step
doubling (the exchanged outputs after the step against those after two half steps from t). A
step whose error exceeds 1, or that crossed a watched level away from its end, is undone:
every block's state is restored (``fmi2SetFMUstate``), the inputs and outputs at t are made
consistent again, and the step is repeated, shorter. Only accepted points reach the observers
and the stop conditions, so a rejected step leaves no trace in the results.

Steps are shortened to end on every event time, on the stop time, and (with an output
interval) on every output point; after an event the input extrapolation restarts. The
observers see every accepted point (a :class:`~hydrocosim.cosim.observers.TimeSeriesObserver`
with an ``interval`` keeps the points on its grid).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from ..errors import ModelError
from ..signals import Pending
from .algorithms import CouplingAlgorithm
from .events import CROSSING_TOLERANCE, MAX_CROSSING_TRIALS, CrossingWatch, EventTimes
from .observers import Observer
from .simulator import Simulator
from .step_control import StepControl, StepController
from .stopping import StopCondition


@dataclass
class StepStatistics:
    """What an adaptive run did."""

    accepted: int = 0
    """Accepted communication steps."""
    rejected_error: int = 0
    """Steps repeated because their error exceeded the tolerance."""
    rejected_crossing: int = 0
    """Steps repeated to end on a crossing."""
    at_min_step: int = 0
    """Accepted steps of ``min_step`` whose error exceeded the tolerance."""
    smallest: float = math.inf
    """Smallest accepted step [s]."""
    largest: float = 0.0
    """Largest accepted step [s]."""
    limiting: dict[str, int] = field(default_factory=dict)
    """Per input (``Block.input``): how many rejections it caused."""

    @property
    def rejected(self) -> int:
        """All repeated steps."""
        return self.rejected_error + self.rejected_crossing

    def as_dict(self) -> dict[str, object]:
        """JSON-ready figures."""
        return {
            "steps_done": self.accepted,
            "steps_rejected": self.rejected,
            "rejected_error": self.rejected_error,
            "rejected_crossing": self.rejected_crossing,
            "steps_at_min_step": self.at_min_step,
            "smallest_step": self.smallest if self.accepted else None,
            "largest_step": self.largest if self.accepted else None,
            "rejections_by_input": dict(sorted(self.limiting.items())),
        }


def check_state_support(simulators: Mapping[str, Simulator]) -> None:
    """:class:`ModelError` naming the first block that cannot save and restore its state."""
    for name, sim in simulators.items():
        if not sim.can_save_state:
            path = getattr(sim, "path", None)
            what = f"{name} ({path})" if path is not None else name
            raise ModelError(
                f"adaptive communication steps repeat rejected steps, which needs every FMU to "
                f"get and set its state: {what} declares canGetAndSetFMUstate = false; use a "
                "fixed coupling step"
            )


def error_order(extrapolation: str) -> float:
    """The order in h of the input error: 2 with linear extrapolation, 1 with held inputs."""
    return 2.0 if extrapolation == "linear" else 1.0


class AdaptiveLoop:
    """Runs the blocks from ``start`` to ``stop`` with error-controlled steps."""

    def __init__(
        self,
        simulators: Mapping[str, Simulator],
        algorithm: CouplingAlgorithm,
        control: StepControl,
        *,
        start: float,
        stop: float,
        events: EventTimes,
        crossings: CrossingWatch,
        observers: Sequence[Observer],
        stop_conditions: Sequence[StopCondition],
        output_interval: float | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> None:
        self.sims = list(simulators.values())
        self.algorithm = algorithm
        self.control = control
        self.start, self.stop = start, stop
        self.events, self.crossings = events, crossings
        self.observers, self.stop_conditions = list(observers), list(stop_conditions)
        self.output_interval = output_interval
        self.progress = progress
        self.stats = StepStatistics()
        self.time = start
        """The last accepted communication point [s]."""
        self.end_reason: str | None = None
        self.signal: int | None = None
        self._k = 0
        self._exchanged: list = []

    # -- where the next step may end -----------------------------------------------------------
    def _next_output(self, t: float) -> float | None:
        interval = self.output_interval
        if interval is None:
            return None
        n = math.floor((t - self.start) / interval + 1e-9) + 1
        return self.start + n * interval

    def _target(self, t: float, h: float) -> tuple[float, float, bool]:
        """(step, end time, whether the end is an event) of a step of at most ``h`` from
        ``t``: shortened to the next event, output point or the stop time, and split evenly
        where a full step would leave a sliver before it."""
        limits = [(self.stop, True)]
        event = self.events.next_after(t)
        if event is not None:
            limits.append((event, True))
        output = self._next_output(t)
        if output is not None and output < self.stop:
            limits.append((output, False))
        target, is_event = min(limits)
        gap = target - t
        if h >= gap * (1.0 - 1e-9):
            return gap, target, is_event
        if h > 0.5 * gap:
            h = 0.5 * gap  # two equal steps, not a long one and a sliver
        return h, t + h, False

    # -- the loop ---------------------------------------------------------------------------
    def _observe(self, t: float) -> None:
        for obs in self.observers:
            obs.observe(self._k, t)

    def _undo(self, t: float, history: object) -> None:
        self.algorithm.restore_states()
        self.algorithm.set_history(history)  # type: ignore[arg-type]
        self.algorithm.restart()
        self.algorithm.transfer(t)

    def _attempt(self, t: float, step: float, t_new: float, event_end: bool, at_event: bool):
        """One step of ``step`` from ``t``, inputs consistent at ``t_new`` afterwards (before
        an event's jump); the relative error of the step and where it is."""
        alg, c = self.algorithm, self.control
        alg.step = step
        alg.event_at_start = at_event
        alg.do_step(self._k, t)
        # at an event a master-driven input may jump: judge the step by the values just
        # before it, then start the next one from those after it
        alg.transfer(t_new, before=event_end)
        return alg.input_error(c.rtol, c.atol)

    def _attempt_doubled(
        self, t: float, step: float, t_new: float, event_end: bool, at_event: bool, history
    ):
        """Step doubling (Richardson): one step of ``step``, then, from ``t`` again, two half
        steps; the relative error of the exchanged outputs between the two at ``t_new`` (the
        blocks stay where the half steps took them)."""
        alg, c = self.algorithm, self.control
        self._attempt(t, step, t_new, event_end, at_event)
        full = [values[i] for values, i, _ in self._exchanged]
        self._undo(t, history)
        middle = t + 0.5 * step
        self._attempt(t, middle - t, middle, False, at_event)
        alg.accept()
        self._attempt(middle, t_new - middle, t_new, event_end, False)
        worst, where = 0.0, ""
        for (values, i, label), a in zip(self._exchanged, full, strict=True):
            b = values[i]
            ratio = abs(a - b) / (c.atol + c.rtol * max(abs(a), abs(b)))
            if not ratio <= worst:  # also a NaN
                worst, where = ratio, label
        return worst, where

    def run(self, interrupted: Pending) -> None:
        """Step to the stop time (or a stop condition); :attr:`time` is the last accepted
        point. Raises what the blocks raise (FMUError) and KeyboardInterrupt on a signal."""
        alg, c = self.algorithm, self.control
        doubling = c.error == "doubling"
        # the local error of a step: O(h^(q+1)) in the outputs (doubling), one order less
        # in the inputs (the input error)
        order = error_order(alg.extrapolation) + (1.0 if doubling else 0.0)
        controller = StepController(c, order)
        alg.track_inputs = True
        self._exchanged = alg.exchanged_outputs()
        t = self.start
        alg.transfer(t)
        self.crossings.keep()
        self._observe(t)
        h = c.first_step
        at_event = True  # the start: no history to extrapolate from
        span = self.stop - self.start
        while t < self.stop:
            for cond in self.stop_conditions:
                self.end_reason = cond.check(t)
                if self.end_reason is not None:
                    return
            if interrupted:
                self.signal = interrupted.signum
                raise KeyboardInterrupt
            alg.save_states()
            history = alg.history()
            step, t_new, event_end = self._target(t, h)
            trials = 0
            while True:
                if doubling:
                    error, where = self._attempt_doubled(
                        t, step, t_new, event_end, at_event, history
                    )
                else:
                    error, where = self._attempt(t, step, t_new, event_end, at_event)
                accept, proposal = controller.judge(error, step)
                if not accept:
                    self.stats.rejected_error += 1
                    self.stats.limiting[where] = self.stats.limiting.get(where, 0) + 1
                    self._undo(t, history)
                    step, t_new, event_end = self._target(t, proposal)
                    continue
                if error > 1.0:
                    self.stats.at_min_step += 1
                fraction = self.crossings.first_crossing()
                if (
                    fraction is not None
                    and fraction < 1.0 - CROSSING_TOLERANCE
                    and trials < MAX_CROSSING_TRIALS
                ):
                    # a level crossed inside the step: end the step on it
                    trials += 1
                    self.stats.rejected_crossing += 1
                    self._undo(t, history)
                    step = max(fraction * step, min(c.min_step, step))
                    t_new, event_end = t + step, True
                    continue
                if fraction is not None:
                    event_end = True
                if event_end:
                    alg.transfer(t_new)
                break
            alg.accept()
            t = t_new
            self.time = t
            self._k += 1
            st = self.stats
            st.accepted += 1
            st.smallest, st.largest = min(st.smallest, step), max(st.largest, step)
            self.crossings.keep()
            self._observe(t)
            at_event = event_end or self.events.at(t)
            h = proposal
            if self.progress is not None and st.accepted % 50 == 0:
                self.progress(round(1000 * (t - self.start) / span), 1000)
