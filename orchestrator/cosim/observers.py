"""Observers: recording results (libcosim's *observer* role).

An observer is any object with ``setup(simulators, n_steps)``, ``observe(k, time)`` and
``close_run()`` (:class:`Observer`); the execution calls it at every communication point, after
the inputs and outputs were made consistent.
:class:`TimeSeriesObserver` records chosen outputs at every ``interval_steps``-th communication
point into a preallocated float64 array (no pandas, no allocation in the loop) and turns them
into a DataFrame at the end: column ``time`` [s] plus ``<Block>.<variable>`` per output.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np
import pandas as pd

from ..errors import ModelError
from .connections import VariableRef
from .simulator import Simulator


class Observer(Protocol):
    """What the execution needs of an observer."""

    def setup(self, simulators: Mapping[str, Simulator], n_steps: int) -> None:
        """Resolve what it records; the run has ``n_steps`` communication steps."""
        ...

    def observe(self, k: int, time: float) -> None:
        """Communication point ``k`` at ``time`` [s] (outputs consistent)."""
        ...

    def close_run(self) -> None:
        """The run ended (at the end time, by a stop condition or early)."""
        ...


class TimeSeriesObserver:
    """Records outputs on the output grid t = start + n·(interval_steps·Δt).

    The last communication point is always recorded. If the run stops early, :meth:`close_run`
    adds the last good point when it is not on the output grid.

    For a run of unknown length (``setup`` with ``n_steps = 0``: error-controlled steps) the
    rows grow as points come (doubling the preallocated array), and ``interval`` [s], if
    given, is the output grid t = n·interval: points off it are kept only as the last point.
    """

    def __init__(
        self,
        variables: Sequence[VariableRef] | None = None,
        interval_steps: int = 1,
        interval: float | None = None,
    ) -> None:
        if interval_steps < 1:
            raise ValueError("interval_steps must be at least 1")
        if interval is not None and not interval > 0.0:
            raise ValueError(f"interval must be > 0 s, got {interval}")
        self.variables = list(variables) if variables is not None else None
        """Recorded outputs, or ``None`` for every bound output of every block."""
        self.interval_steps = int(interval_steps)
        """Record every n-th communication point."""
        self.interval = interval
        """Output interval [s] of a run of unknown length (``None``: every point)."""
        self._open = False
        self._spare_time = -math.inf
        self._groups: list[tuple[Simulator, np.ndarray | slice, int, int]] = []
        self._columns: list[str] = []
        self._data = np.zeros((0, 1))
        self._row = 0
        self._n_steps = 0
        self._spare_k = -1
        self._last_k = -1

    def setup(self, simulators: Mapping[str, Simulator], n_steps: int) -> None:
        """Resolve variables and allocate rows for ``n_steps`` communication steps."""
        wanted: dict[str, list[str]] = {}
        if self.variables is None:
            for name, sim in simulators.items():
                wanted[name] = list(sim.output_names)
        else:
            for ref in self.variables:
                found = simulators.get(ref.block)
                if found is None or ref.variable not in found.output_names:
                    raise ModelError(
                        f"cannot record {ref}: not an output of a block ({', '.join(simulators)})"
                    )
                wanted.setdefault(ref.block, []).append(ref.variable)
        self._groups, self._columns = [], ["time"]
        col = 1
        for name, variables in wanted.items():
            sim = simulators[name]
            idx = np.array([sim.output_index(v) for v in variables], dtype=np.intp)
            # consecutive outputs (the usual case: all of them) are copied as a slice
            contiguous = len(idx) > 0 and bool(np.all(np.diff(idx) == 1))
            where = slice(int(idx[0]), int(idx[-1]) + 1) if contiguous else idx
            self._groups.append((sim, where, col, col + len(idx)))
            self._columns += [f"{name}.{v}" for v in variables]
            col += len(idx)
        self._n_steps = int(n_steps)
        self._open = self._n_steps <= 0
        m = self.interval_steps
        rows = 1023 if self._open else n_steps // m + 1 + (1 if n_steps % m else 0)
        self._data = np.full((rows + 1, col), np.nan)  # + 1 spare row for the last good point
        self._row = 0
        self._spare_k = self._last_k = -1
        self._spare_time = -math.inf

    @property
    def columns(self) -> list[str]:
        """Column names: ``time`` then ``<Block>.<variable>``."""
        return list(self._columns)

    def _write(self, row: int, time: float) -> None:
        data = self._data
        data[row, 0] = time
        for sim, where, c0, c1 in self._groups:
            if isinstance(where, slice):
                data[row, c0:c1] = sim.outputs[where]
            else:
                np.take(sim.outputs, where, out=data[row, c0:c1])

    def _on_grid(self, time: float) -> bool:
        interval = self.interval
        if interval is None:
            return True
        n = round(time / interval)
        return abs(n * interval - time) <= 1e-9 * max(interval, abs(time))

    def _observe_open(self, k: int, time: float) -> None:
        if not self._on_grid(time):
            self._write(self._data.shape[0] - 1, time)
            self._spare_k, self._spare_time = k, time
            return
        if self._row == self._data.shape[0] - 1:  # full: double, keeping the spare row last
            grown = np.full((2 * self._row + 1, self._data.shape[1]), np.nan)
            grown[: self._row] = self._data[: self._row]
            grown[-1] = self._data[-1]
            self._data = grown
        self._write(self._row, time)
        self._row += 1
        self._last_k = k

    def observe(self, k: int, time: float) -> None:
        """Record communication point ``k`` at ``time`` [s] if it is on the output grid."""
        if self._open:
            self._observe_open(k, time)
            return
        if k % self.interval_steps == 0 or k == self._n_steps:
            self._write(self._row, time)
            self._row += 1
            self._last_k = k
        else:
            self._write(self._data.shape[0] - 1, time)
            self._spare_k = k

    def close_run(self) -> None:
        """After an early stop: keep the last good point if it was off the output grid."""
        if self._spare_k > self._last_k:
            if self._row == self._data.shape[0] - 1:
                self._data = np.vstack([self._data, self._data[-1:]])
            self._data[self._row] = self._data[-1]
            self._row += 1
            self._last_k = self._spare_k

    @property
    def last_time(self) -> float | None:
        """Time of the last recorded row [s], or ``None``."""
        return float(self._data[self._row - 1, 0]) if self._row else None

    def to_array(self) -> np.ndarray:
        """Recorded rows (a copy), shape (rows, 1 + outputs)."""
        return self._data[: self._row].copy()

    def to_frame(self) -> pd.DataFrame:
        """Recorded rows as a DataFrame: ``time`` and ``<Block>.<variable>`` columns."""
        return pd.DataFrame(self.to_array(), columns=self._columns)
