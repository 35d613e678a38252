"""Running an SSP package in other co-simulation tools, and the master's model of how they couple.

* :func:`run_libcosim` — the Open Simulation Platform's libcosim (PyPI ``libcosimpy``),
* :func:`run_ecos` — ecos (PyPI ``ecospy``; needs Intel TBB loaded first, :func:`load_ecospy`),
* :func:`run_fmpy_ssp` — ``fmpy.ssp.simulate_ssp``.

Each returns a DataFrame like the master's: ``time`` [s] and ``<Component>.<variable>`` columns
on the grid t_k = start + k·Δt. They are thin adapters: the package runs unchanged.

All three tools use a Jacobi scheme in which every FMU's outputs are read right after its
``doStep`` — before the new inputs are set. Direct-feedthrough outputs (the turbine's torque and
head, the shafting's angular acceleration) are therefore transferred as computed from the
inputs of the step before, one step old. The master's Jacobi scheme instead re-reads them after
setting the inputs at every communication point (dependency order). The difference is O(Δt),
measured in docs/interop.md. :class:`LaggedJacobiAlgorithm` is the master's model of the tools'
scheme: with it the master reproduces libcosim, ecos and fmpy.ssp to rounding, which shows that
the package carries the same system.
"""

from __future__ import annotations

import ctypes
import glob
import os
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..cosim.algorithms import CouplingAlgorithm, check_outputs_finite
from ..cosim.connections import Connection
from ..cosim.manipulators import Manipulator
from ..cosim.simulator import Simulator
from .ssp import PARAMETER_SET, SspSystem, read_ssp


class LaggedJacobiAlgorithm(CouplingAlgorithm):
    """Jacobi coupling with outputs read right after each ``doStep`` (libcosim, ecos, fmpy.ssp).

    Call order as for :class:`~hydrocosim.cosim.algorithms.JacobiAlgorithm`. ``initialize`` runs
    ``init_passes`` passes of (set inputs, get outputs) on every block, then copies outputs to
    inputs (libcosim and ecos: one pass per block; fmpy.ssp: none, every connected input starts
    at 0.0). ``do_step`` sets inputs, steps, gets outputs, then copies outputs to inputs for the
    next step. ``refresh`` (ecos) also sets the inputs and re-reads the outputs at each
    communication point, which changes what is observed (fresh feedthrough outputs) but not
    what is transferred.
    """

    def __init__(
        self, order: Sequence[str], init_passes: int | None = None, refresh: bool = False
    ) -> None:
        super().__init__(order)
        self.init_passes = init_passes
        """Initialisation passes; ``None`` is one per block."""
        self.refresh = refresh
        """Re-read outputs after setting inputs at each communication point."""

    def setup(
        self,
        simulators: Mapping[str, Simulator],
        connections: Sequence[Connection],
        manipulators: Sequence[Manipulator],
        step: float,
    ) -> None:
        super().setup(simulators, connections, manipulators, step)
        for sim in self._sims:
            sim.inputs[:] = 0.0

    def _copy(self) -> None:
        for sim in self._sims:
            for link in self._links[sim.name]:
                sim.inputs[link.target_index] = link.source.outputs[link.source_index]

    def initialize(self, time: float, passes: int | None = None) -> None:
        self._apply_manipulators(time)
        n = self.init_passes if self.init_passes is not None else len(self._sims)
        for _ in range(n):
            for sim in self._sims:
                sim.write_inputs()
                sim.read_outputs()
            self._copy()

    def transfer(self, time: float) -> None:
        self._apply_manipulators(time)
        if self.refresh:
            for sim in self._sims:
                sim.write_inputs()
                sim.read_outputs()
        for sim in self._sims:
            check_outputs_finite(sim, time)

    def do_step(self, k: int, time: float) -> None:
        for sim in self._sims:
            sim.write_inputs()
            sim.do_step(time, self.step)
            sim.read_outputs()
        self._copy()


def _grid(start: float, step: float, n: int) -> np.ndarray:
    return start + step * np.arange(n + 1)


def _plan(ssp: Path | str, stop: float | None) -> tuple[SspSystem, float, float, int]:
    system = read_ssp(ssp)
    end = stop if stop is not None else system.stop
    if end is None or system.step is None:
        raise ValueError(f"{ssp}: needs a stop time and an OSP FixedStepAlgorithm step")
    n = round((end - system.start) / system.step)
    return system, end, system.step, n


def _outputs(system, variables: Iterable[str] | None) -> list[tuple[str, str]]:
    if variables is not None:
        return [tuple(v.split(".", 1)) for v in variables]  # type: ignore[misc]
    return [
        (c.name, name)
        for c in system.components.values()
        for name, kind, _ in c.connectors
        if kind == "output"
    ]


def run_libcosim(
    ssp: Path | str, stop: float | None = None, variables: Iterable[str] | None = None
) -> pd.DataFrame:
    """Run the package in libcosim (``CosimExecution.from_ssp_file``), stepping one
    communication step at a time and reading a last-value observer after each: rows at
    t_1..t_N (libcosimpy initialises inside the first step, so t_0 cannot be observed).

    ``variables`` are ``Component.variable`` names (default: every output connector).
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    system, _, step, n = _plan(ssp, stop)
    wanted = _outputs(system, variables)
    execution = CosimExecution.from_ssp_file(str(ssp))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    refs = {
        name: {v.name.decode(): v.reference for v in execution.slave_variables(i)}
        for name, i in index.items()
    }
    groups: dict[str, list[tuple[str, int]]] = {}
    for comp, var in wanted:
        groups.setdefault(comp, []).append((var, refs[comp][var]))
    rows = np.empty((n, len(wanted)))
    for k in range(n):
        if not execution.step(1):  # the first call also initialises
            raise RuntimeError(f"libcosim failed in step {k} of {ssp}")
        values: list[float] = []
        for comp, refs_ in groups.items():
            values.extend(observer.last_real_values(index[comp], [r for _, r in refs_]))
        rows[k] = values
    columns = [f"{c}.{v}" for c, refs_ in groups.items() for v, _ in refs_]
    return pd.DataFrame(
        np.column_stack([_grid(system.start, step, n)[1:], rows]), columns=["time", *columns]
    )


def load_ecospy():
    """Import ``ecospy`` after loading the ``libtbb`` of the ``tbb`` wheel globally (ecos is
    linked against it, and the wheel's folder is not on the library path)."""
    candidates = glob.glob(os.path.join(sys.prefix, "lib", "libtbb.so.12*"))
    if candidates:
        ctypes.CDLL(sorted(candidates)[0], mode=ctypes.RTLD_GLOBAL)
    import ecospy

    return ecospy


def run_ecos(
    ssp: Path | str, stop: float | None = None, variables: Iterable[str] | None = None
) -> pd.DataFrame:
    """Run the package in ecos (``EcosSimulation(ssp_path=...)``, parameter set
    :data:`~hydrocosim.interop.ssp.PARAMETER_SET`), reading ``Component::variable`` after each step.
    """
    ecospy = load_ecospy()
    ecospy.EcosLib.set_log_level("warn")
    system, _, step, n = _plan(ssp, stop)
    wanted = _outputs(system, variables)
    sim = ecospy.EcosSimulation(step, ssp_path=str(ssp))
    try:
        if not sim.init(system.start, PARAMETER_SET):
            raise RuntimeError(f"ecos could not initialise {ssp}")
        names = [f"{c}::{v}" for c, v in wanted]
        rows = np.empty((n + 1, len(wanted)))
        for k in range(n + 1):
            if k:
                sim.step(1)
            rows[k] = [sim.get_real(name) for name in names]
        sim.terminate()
    finally:
        sim.free()
    return pd.DataFrame(
        np.column_stack([_grid(system.start, step, n), rows]),
        columns=["time", *(f"{c}.{v}" for c, v in wanted)],
    )


def run_fmpy_ssp(ssp: Path | str, stop: float | None = None) -> pd.DataFrame:
    """Run the package with ``fmpy.ssp.simulate_ssp`` as it stands (no parameter set: fmpy
    0.3 ignores the SSD's parameter bindings and cannot set String parameters).

    fmpy labels each row with the time at the start of the step but records the values after
    it, and starts every connector at 0.0; the rows here are re-labelled to t_1..t_N.
    """
    from fmpy.ssp.simulation import simulate_ssp

    system, end, step, n = _plan(ssp, stop)
    result = simulate_ssp(str(ssp), start_time=system.start, stop_time=end, step_size=step)
    frame = pd.DataFrame({name: result[name] for name in result.dtype.names})
    frame = frame.iloc[:n].copy()
    frame["time"] = system.start + step * np.arange(1, len(frame) + 1)
    return frame.reset_index(drop=True)
