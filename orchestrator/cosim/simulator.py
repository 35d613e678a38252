"""The simulator interface: one co-simulation block as the coupling algorithms see it
(libcosim's *slave* role).

:class:`Simulator` holds bound input and output buffers (float64 numpy arrays), one batched
``write_inputs``/``read_outputs`` call each, and ``do_step``. :class:`~hydrocosim.cosim.
fmu_simulator.FMUSimulator` implements it over fmpy; tests implement it with small Python
functions instead.

Call order: ``bind`` → ``setup`` (instantiate, set up, parameters, enter initialisation) →
any number of ``write_inputs``/``read_outputs`` → ``exit_initialization`` →
(``write_inputs``, ``do_step``, ``read_outputs``)* → ``close``.
"""

from __future__ import annotations

import ctypes
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import FMUError, ModelError
from .model import ModelInfo

ParameterValue = float | int | bool | str | tuple[float, ...]
"""Value of an FMU parameter set before initialisation."""


def _scalar_view(array: np.ndarray, given: Any) -> Any:
    """``given`` if it is a ctypes array over ``array``'s memory, else such a view."""
    if isinstance(given, ctypes.Array) and len(given) >= array.size:
        return given
    if array.size == 0:
        return (ctypes.c_double * 1)()
    return np.ctypeslib.as_ctypes(array)  # the same memory (a C-contiguous buffer)


class Simulator(ABC):
    """One co-simulation block: a named FMU instance with bound real inputs and outputs."""

    def __init__(self, name: str, model: ModelInfo) -> None:
        self.name = name
        """Block (instance) name used in connections, e.g. ``Mass1``."""
        self.model = model
        """The block's model description."""
        self.input_names: tuple[str, ...] = ()
        """Names of the bound inputs, in buffer order."""
        self.output_names: tuple[str, ...] = ()
        """Names of the bound outputs, in buffer order."""
        self.inputs = np.zeros(0)
        """Values to write with :meth:`write_inputs` (float64, one per bound input)."""
        self.outputs = np.zeros(0)
        """Values read by :meth:`read_outputs` (float64, one per bound output)."""
        self.input_values: Any = self.inputs
        """:attr:`inputs` for one value at a time (the coupling's scalar arithmetic): the same
        memory, as a buffer whose items are Python floats where the adapter has one (ctypes
        arrays in :class:`~hydrocosim.cosim.fmu_simulator.FMUSimulator`)."""
        self.output_values: Any = self.outputs
        """:attr:`outputs` for one value at a time (see :attr:`input_values`)."""

    def bind(self, inputs: Sequence[str], outputs: Sequence[str]) -> None:
        """Choose the real inputs and outputs exchanged each step and allocate their buffers."""
        for names, causality in ((inputs, "input"), (outputs, "output")):
            for n in names:
                var = self.model.require(n, self.name)
                if var.causality != causality or not var.is_real:
                    raise ModelError(
                        f"{self.name}.{n} is a {var.type} {var.causality}; "
                        f"expected a real {causality}"
                    )
        self.input_names = tuple(inputs)
        self.output_names = tuple(outputs)
        self._allocate()
        # an adapter of its own that allocates numpy buffers only: ctypes views of them
        self.input_values = _scalar_view(self.inputs, self.input_values)
        self.output_values = _scalar_view(self.outputs, self.output_values)

    def _allocate(self) -> None:
        nin, nout = len(self.input_names), len(self.output_names)
        in_c, out_c = (ctypes.c_double * max(nin, 1))(), (ctypes.c_double * max(nout, 1))()
        # numpy views of ctypes arrays: whole-buffer operations on the one, single values
        # (Python floats) on the other
        self.inputs = np.ctypeslib.as_array(in_c)[:nin]
        self.outputs = np.ctypeslib.as_array(out_c)[:nout]
        self.input_values, self.output_values = in_c, out_c

    def input_index(self, name: str) -> int:
        """Position of a bound input in :attr:`inputs`."""
        return self.input_names.index(name)

    def output_index(self, name: str) -> int:
        """Position of a bound output in :attr:`outputs`."""
        return self.output_names.index(name)

    @abstractmethod
    def setup(
        self, start_time: float, stop_time: float, parameters: Mapping[str, ParameterValue]
    ) -> None:
        """Instantiate, set up the experiment [s], set parameters, enter initialisation mode."""

    @abstractmethod
    def exit_initialization(self) -> None:
        """Leave initialisation mode; the block is then ready to step."""

    @abstractmethod
    def write_inputs(self) -> None:
        """Send :attr:`inputs` to the FMU (one batched call)."""

    @abstractmethod
    def read_outputs(self) -> None:
        """Fill :attr:`outputs` from the FMU (one batched call)."""

    def output_reader(self, indices: Sequence[int]) -> Callable[[], None]:
        """A call that refreshes only the outputs at ``indices`` (positions in
        :attr:`outputs`), for reads whose other values would be overwritten unused; by default
        :meth:`read_outputs` (all of them)."""
        return self.read_outputs

    @abstractmethod
    def do_step(self, time: float, step: float) -> None:
        """Advance from communication point ``time`` by ``step`` [s]; :class:`FMUError` on
        failure."""

    @abstractmethod
    def close(self) -> None:
        """Terminate and free the instance; safe to call more than once."""

    # -- the block's state, for a master that repeats steps (adaptive steps) ------------------
    may_restore = False
    """Set by a master that may restore a state saved before the current communication point
    (an FMU is told so in ``doStep``)."""

    @property
    def can_save_state(self) -> bool:
        """True if :meth:`save_state` and :meth:`restore_state` work (for an FMU: its
        ``canGetAndSetFMUstate``)."""
        return False

    def save_state(self) -> None:
        """Keep the block's whole state now (one slot: a later call replaces it)."""
        raise NotImplementedError(f"{self.name} cannot save its state")

    def restore_state(self) -> None:
        """Go back to the state kept by the last :meth:`save_state` (the slot is kept, so a
        step may be repeated more than once)."""
        raise NotImplementedError(f"{self.name} cannot restore its state")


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
