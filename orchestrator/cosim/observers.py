"""Observers: recording results (libcosim's *observer* role).

An observer is any object with ``setup(simulators, n_steps)``, ``observe(k, time)`` and
``close_run()`` (:class:`Observer`); the execution calls it at every communication point, after
the inputs and outputs were made consistent.
:class:`TimeSeriesObserver` records chosen outputs at every ``interval_steps``-th communication
point into a preallocated float64 array (no pandas, no allocation in the loop) and turns them
into a DataFrame at the end: column ``time`` [s] plus ``<Block>.<variable>`` per output.
"""

from __future__ import annotations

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
    """

    def __init__(
        self, variables: Sequence[VariableRef] | None = None, interval_steps: int = 1
    ) -> None:
        if interval_steps < 1:
            raise ValueError("interval_steps must be at least 1")
        self.variables = list(variables) if variables is not None else None
        """Recorded outputs, or ``None`` for every bound output of every block."""
        self.interval_steps = int(interval_steps)
        """Record every n-th communication point."""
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
        m = self.interval_steps
        rows = n_steps // m + 1 + (1 if n_steps % m else 0)
        self._data = np.full((rows + 1, col), np.nan)  # + 1 spare row for the last good point
        self._row = 0
        self._spare_k = self._last_k = -1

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

    def observe(self, k: int, time: float) -> None:
        """Record communication point ``k`` at ``time`` [s] if it is on the output grid."""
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
