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

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from ..errors import ModelError
from .model import ModelInfo

ParameterValue = float | int | bool | str | tuple[float, ...]
"""Value of an FMU parameter set before initialisation."""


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

    def _allocate(self) -> None:
        self.inputs = np.zeros(len(self.input_names))
        self.outputs = np.zeros(len(self.output_names))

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
