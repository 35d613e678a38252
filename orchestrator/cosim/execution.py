"""Execution: wires simulators, connections, algorithm, manipulators and an observer, and runs
them on the fixed communication grid t_k = start + k·Δt (never ``t += Δt``).

One step is: ``algorithm.transfer(t_k)`` (manipulators, then consistent values), observer,
``algorithm.do_step``. A failing FMU (Discard/Error/Fatal, exception, NaN/Inf) or Ctrl-C stops
the run: the results up to the last good communication point are kept and the run is marked
incomplete. SIGTERM and SIGHUP end it exactly as Ctrl-C does (:mod:`hydrocosim.signals`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import pandas as pd

from ..errors import FMUError, HydrocosimError, RunError, RunInterrupted
from ..signals import Pending, deferred_interrupts
from .algorithms import CouplingAlgorithm
from .connections import Connection, VariableRef, check_connections
from .manipulators import Manipulator
from .observers import Observer, TimeSeriesObserver
from .simulator import ParameterValue, Simulator
from .stopping import StopCondition

ProgressCallback = Callable[[int, int], None]
"""Called as ``progress(k, n_steps)`` now and then during the run."""


def grid_steps(start: float, stop: float, step: float) -> int:
    """Number of steps N with start + N·step = stop (to 1e-9 relative); ``ValueError`` if
    the span is not a whole number of steps."""
    if step <= 0.0 or stop <= start:
        raise ValueError(f"need step > 0 and stop > start, got step {step}, [{start}, {stop}]")
    n = round((stop - start) / step)
    if n < 1 or not math.isclose(start + n * step, stop, rel_tol=1e-9, abs_tol=1e-12):
        raise ValueError(f"the span [{start}, {stop}] s is not a whole number of steps of {step} s")
    return n


@dataclass
class RunResult:
    """What a run produced."""

    frame: pd.DataFrame
    """Recorded results: ``time`` [s] and ``<Block>.<variable>`` columns."""
    complete: bool
    """False if the run stopped before the end time."""
    error: HydrocosimError | None = None
    """Why the run stopped early, if it did."""
    n_steps: int = 0
    """Communication steps planned."""
    steps_done: int = 0
    """Communication steps completed."""
    messages: dict[str, list[str]] = field(default_factory=dict)
    """Last log messages of each FMU that sent any."""
    end_reason: str | None = None
    """Why a complete run ended before the stop time (a stop condition), if it did."""

    @property
    def message(self) -> str | None:
        """One-line reason of an early stop, or ``None``."""
        return str(self.error) if self.error is not None else None


class Execution:
    """A co-simulation of bound blocks on one fixed communication step."""

    def __init__(
        self,
        simulators: Mapping[str, Simulator],
        connections: Sequence[Connection],
        algorithm: CouplingAlgorithm,
        *,
        start: float,
        stop: float,
        step: float,
        manipulators: Sequence[Manipulator] = (),
        observer: TimeSeriesObserver | None = None,
        observers: Sequence[Observer] = (),
        parameters: Mapping[str, Mapping[str, ParameterValue]] | None = None,
        progress: ProgressCallback | None = None,
        stop_conditions: Sequence[StopCondition] = (),
    ) -> None:
        self.simulators = dict(simulators)
        """Blocks by name."""
        self.connections = list(connections)
        """Output → input connections."""
        self.algorithm = algorithm
        """Coupling scheme."""
        self.manipulators = list(manipulators)
        """Master-driven inputs."""
        self.observer = observer or TimeSeriesObserver()
        """Result recorder: its rows are :attr:`RunResult.frame`."""
        self.observers: list[Observer] = [self.observer, *observers]
        """Every observer, the recorder first."""
        self.parameters = {k: dict(v) for k, v in (parameters or {}).items()}
        """Parameters per block, set before initialisation."""
        self.start, self.stop, self.step = float(start), float(stop), float(step)
        self.n_steps = grid_steps(self.start, self.stop, self.step)
        """Number of communication steps."""
        self.progress = progress
        self.stop_conditions = list(stop_conditions)
        """Conditions checked at every communication point; the first that holds ends the run
        (complete, with :attr:`RunResult.end_reason`)."""
        self._end_reason: str | None = None
        self._signal: int | None = None  # the signal that interrupted the run, if one did

    def _step_all(self, interrupted: Pending) -> None:
        """The stepping loop; ``self._last_k`` is the last communication point recorded."""
        alg, n = self.algorithm, self.n_steps
        observers = self.observers
        every = max(1, n // 200)
        for k in range(n + 1):
            t = self.start + k * self.step
            alg.transfer(t)
            for obs in observers:
                obs.observe(k, t)
            self._last_k = k
            if k == n:
                break
            for cond in self.stop_conditions:
                self._end_reason = cond.check(t)
                if self._end_reason is not None:
                    return
            if interrupted:
                self._signal = interrupted.signum
                raise KeyboardInterrupt
            alg.do_step(k, t)
            if self.progress is not None and k % every == 0:
                self.progress(k, n)

    def _close_observers(self) -> None:
        for obs in self.observers:
            obs.close_run()

    def time(self, k: int) -> float:
        """Communication point k: start + k·step [s]."""
        return self.start + k * self.step

    def _bind(self) -> None:
        driven: list[VariableRef] = [r for m in self.manipulators for r in m.targets]
        check_connections(
            {n: s.model for n, s in self.simulators.items()}, self.connections, driven
        )
        targets = {c.target for c in self.connections} | set(driven)
        for name, sim in self.simulators.items():
            inputs = [v for v in sim.model.names("input") if VariableRef(name, v) in targets]
            outputs = [v for v in sim.model.names("output") if sim.model.variables[v].is_real]
            sim.bind(inputs, outputs)
        self.algorithm.setup(self.simulators, self.connections, self.manipulators, self.step)
        for m in self.manipulators:
            m.bind(self.simulators)
        for cond in self.stop_conditions:
            cond.bind(self.simulators)
        for obs in self.observers:
            obs.setup(self.simulators, self.n_steps)

    def run(self) -> RunResult:
        """Run from start to stop; never raises for FMU failures, Ctrl-C or an unexpected
        exception while stepping (:class:`RunError`; see :class:`RunResult`), but raises
        bad-input errors (:class:`ModelError`, :class:`InvalidConnectionError`) before stepping.

        Ctrl-C (SIGINT), SIGTERM and SIGHUP only set a flag that is checked between steps, so
        the interrupt never lands inside an FMU's own (Python) code; a second signal interrupts
        at once. Every FMU is closed (its temporary folder removed) on every way out.
        """
        self._bind()
        error: HydrocosimError | None = None
        self._last_k = -1
        self._signal = None
        try:
            with deferred_interrupts() as loading:
                for sim in self.simulators.values():
                    sim.setup(self.start, self.stop, self.parameters.get(sim.name, {}))
                    if loading:
                        break
                if not loading:
                    self.algorithm.initialize(self.start)
                    for sim in self.simulators.values():
                        sim.exit_initialization()
            if loading:
                self._signal = loading.signum
                raise KeyboardInterrupt
            # after loading the FMUs: an embedded interpreter may reset the signal handlers
            with deferred_interrupts() as interrupted:
                self._step_all(interrupted)
        except FMUError as exc:
            error = exc
        except KeyboardInterrupt:
            error = RunInterrupted(self.time(max(self._last_k, 0)), self._signal)
        except HydrocosimError:
            raise  # bad input found while loading (ModelError): nothing was computed
        except Exception as exc:  # a bug in an adapter or manipulator: keep what was computed
            error = RunError(self.time(max(self._last_k, 0)), f"{type(exc).__name__}: {exc}")
            error.__cause__ = exc
        finally:
            if error is not None:
                self._close_observers()
            messages = {}
            for sim in self.simulators.values():
                log = getattr(sim, "messages", None)
                if log:
                    messages[sim.name] = list(log)
                sim.close()
        if self.progress is not None and error is None:
            self.progress(self.n_steps, self.n_steps)
        done = self.n_steps if error is None and self._end_reason is None else max(self._last_k, 0)
        if self._end_reason is not None:
            self._close_observers()
        frame = self.observer.to_frame()
        return RunResult(
            frame=frame,
            complete=error is None,
            error=error,
            n_steps=self.n_steps,
            steps_done=done,
            messages=messages,
            end_reason=self._end_reason,
        )
