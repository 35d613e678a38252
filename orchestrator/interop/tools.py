"""Running an SSP package in other co-simulation tools, and the master's model of how they couple.

* :func:`run_libcosim` — the Open Simulation Platform's libcosim (PyPI ``libcosimpy``),
* :func:`run_ecos` — ecos (PyPI ``ecospy``; needs Intel TBB loaded first, :func:`load_ecospy`),
* :func:`run_fmpy_ssp` — ``fmpy.ssp.simulate_ssp``,
* :func:`run_fmu_container` — the FMU Container of fmu-manipulation-toolbox (PyPI
  ``fmu-manipulation-toolbox``): the package's FMUs, connections and parameter sets made one
  FMU, which fmpy runs as any other (:func:`fmu_container`).

Each returns a DataFrame like the master's: ``time`` [s] and ``<Component>.<variable>`` columns
on the grid t_k = start + k·Δt. They are thin adapters: the package runs unchanged.

All four tools use a Jacobi scheme in which every FMU's outputs are read right after its
``doStep`` — before the new inputs are set. Direct-feedthrough outputs (the turbine's torque and
head, the shafting's angular acceleration) are therefore transferred as computed from the
inputs of the step before, one step old. The master's Jacobi scheme instead re-reads them after
setting the inputs at every communication point (dependency order). The difference is O(Δt),
measured in docs/interop.md. :class:`LaggedJacobiAlgorithm` is the master's model of the tools'
scheme: with it the master reproduces libcosim, ecos and fmpy.ssp to rounding, which shows that
the package carries the same system.
"""

from __future__ import annotations

import contextlib
import ctypes
import glob
import os
import shutil
import sys
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..cosim.algorithms import CouplingAlgorithm, check_outputs_finite
from ..cosim.connections import Connection, VariableRef
from ..cosim.manipulators import Manipulator
from ..cosim.simulator import Simulator
from .ssp import PARAMETER_SET, SspSystem, extract_fmus, read_ssp, ssp_temp_dir


class LaggedJacobiAlgorithm(CouplingAlgorithm):
    """Jacobi coupling with outputs read right after each ``doStep`` (libcosim, ecos, fmpy.ssp,
    the FMU Container).

    Call order as for :class:`~hydrocosim.cosim.algorithms.JacobiAlgorithm`. ``initialize`` runs
    ``init_passes`` passes of (set inputs, get outputs) on every block, then copies outputs to
    inputs (libcosim and ecos: one pass per block; fmpy.ssp: none, every connected input starts
    at 0.0). ``do_step`` sets inputs, steps, gets outputs, then copies outputs to inputs for the
    next step. ``refresh`` (ecos) also sets the inputs and re-reads the outputs at each
    communication point, which changes what is observed (fresh feedthrough outputs) but not
    what is transferred. ``first_pass`` (the FMU Container) replaces the initialisation passes:
    the inputs stay at their start values through initialisation, every output is read once
    it is over, then one pass in ``first_pass`` order sets each block's inputs from the outputs
    read so far and reads its outputs, before the first step.
    """

    def __init__(
        self,
        order: Sequence[str],
        init_passes: int | None = None,
        refresh: bool = False,
        first_pass: Sequence[str] | None = None,
    ) -> None:
        super().__init__(order)
        self.init_passes = init_passes
        """Initialisation passes; ``None`` is one per block."""
        self.refresh = refresh
        """Re-read outputs after setting inputs at each communication point."""
        self.first_pass = list(first_pass) if first_pass is not None else None
        """The order of the pass after initialisation (FMU Container), or ``None``."""
        self._pending_first = False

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
        if self.first_pass is not None:  # the inputs' start values; the pass comes after
            for sim in self._sims:
                sim.write_inputs()
            self._pending_first = True
            return
        n = self.init_passes if self.init_passes is not None else len(self._sims)
        if n == 0:  # nothing transferred; the outputs read for the record and stop conditions
            for sim in self._sims:
                sim.read_outputs()
        for _ in range(n):
            for sim in self._sims:
                sim.write_inputs()
                sim.read_outputs()
            self._copy()

    def _run_first_pass(self) -> None:
        """Every output at the start inputs, then the ordered pass (FMU Container)."""
        self._pending_first = False
        for sim in self._sims:
            sim.read_outputs()
        sims = {sim.name: sim for sim in self._sims}
        for name in self.first_pass or ():
            sim = sims[name]
            for link in self._links[name]:
                sim.inputs[link.target_index] = link.source.outputs[link.source_index]
            sim.write_inputs()
            sim.read_outputs()
        self._copy()

    def transfer(self, time: float, before: bool = False) -> None:
        self._apply_manipulators(time)
        if self._pending_first:
            self._run_first_pass()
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


def container_first_pass(system: SspSystem) -> list[str]:
    """The order in which the FMU Container of ``system`` (:func:`fmu_container`) passes the
    values of its links once its FMUs are initialised, as fmu-manipulation-toolbox 2.0 orders
    them: a topological sort of the links (an FMU after the FMUs whose outputs it takes, the
    FMUs' declared dependencies unread), ties in the order of the components, a loop cut before
    its first component (the container logs a warning)."""
    names = list(system.components)
    feeds: dict[str, set[str]] = {n: set() for n in names}
    for c in system.connections:
        if c.source.block != c.target.block:
            feeds[c.source.block].add(c.target.block)
    waiting = {n: sum(n in targets for targets in feeds.values()) for n in names}
    order: list[str] = []
    remaining = list(names)
    while remaining:
        ready = [n for n in remaining if waiting[n] == 0]
        name = ready[0] if ready else remaining[0]
        order.append(name)
        remaining.remove(name)
        for target in feeds[name]:
            waiting[target] -= 1
    return order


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
    if variables is not None:  # a component's name may hold dots (a plant's unit1.Shafting)
        refs = [VariableRef.parse_among(v, system.components) for v in variables]
        return [(r.block, r.variable) for r in refs]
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


@contextlib.contextmanager
def _own_tmpdir() -> Iterator[None]:
    """TMPDIR a fresh folder for the block (a library's leftovers in it), removed after."""
    folder = tempfile.mkdtemp(prefix="hydrocosim-ecos-")
    before = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = folder
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = before
        shutil.rmtree(folder, ignore_errors=True)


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
    with _own_tmpdir():  # ecos unpacks the package into TMPDIR and leaves it there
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


def run_fmpy_ssp(
    ssp: Path | str, stop: float | None = None, parameters: bool = True
) -> pd.DataFrame:
    """Run the package with ``fmpy.ssp.simulate_ssp``, with the package's parameter sets
    (fmpy 0.3 ignores the SSD's parameter bindings: they are handed over as its
    ``parameter_set``, every value under ``<Component>.<name>``) unless ``parameters`` is
    False. No parameter of the package is a String (fmpy.ssp cannot set one).

    fmpy labels each row with the time at the start of the step but records the values after
    it, and starts every connector at 0.0; the rows here are re-labelled to t_1..t_N.
    """
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    system, end, step, n = _plan(ssp, stop)
    values = [
        Parameter(name=f"{c.name}.{name}", value=value)
        for c in system.components.values()
        for name, value in c.parameters.items()
    ]
    result = simulate_ssp(
        str(ssp),
        start_time=system.start,
        stop_time=end,
        step_size=step,
        parameter_set=ParameterSet(name=PARAMETER_SET, parameters=values) if parameters else None,
    )
    frame = pd.DataFrame({name: result[name] for name in result.dtype.names})
    frame = frame.iloc[:n].copy()
    frame["time"] = system.start + step * np.arange(1, len(frame) + 1)
    return frame.reset_index(drop=True)


def fmu_container(
    ssp: Path | str,
    folder: Path | str,
    variables: Iterable[str] | None = None,
    fmi_version: int = 2,
) -> Path:
    """The package as one FMU Container (fmu-manipulation-toolbox's ``Assembly``, from a JSON
    description written into ``folder``): the package's FMUs, its connections as the
    container's links, every value of its parameter sets as a start value, and ``variables``
    (``Component.variable``; default every output connector) as the container's outputs of
    the same names. The container's own SSP reader takes no parameter set, hence the JSON.
    Returns the container FMU (``folder/system.fmu``)."""
    import json

    from fmu_manipulation_toolbox.assembly import Assembly

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    system = read_ssp(ssp)
    with ssp_temp_dir() as tmp:
        for name, path in extract_fmus(ssp, tmp).items():
            shutil.copyfile(path, folder / f"{name}.fmu")
    description = {
        "name": "system.fmu",
        "step_size": system.step,
        "auto_link": False,
        "auto_input": False,
        "auto_output": False,
        "fmu": [f"{name}.fmu" for name in system.components],
        "link": [
            [f"{c.source.block}.fmu", c.source.variable, f"{c.target.block}.fmu", c.target.variable]
            for c in system.connections
        ],
        "output": [[f"{c}.fmu", v, f"{c}.{v}"] for c, v in _outputs(system, variables)],
        "start": [
            [f"{c.name}.fmu", name, value if isinstance(value, bool) else repr(value)]
            for c in system.components.values()
            for name, value in c.parameters.items()
        ],
    }
    (folder / "system.json").write_text(json.dumps(description, indent=1))
    Assembly("system.json", fmu_directory=folder).make_fmu(fmi_version=fmi_version)
    return folder / "system.fmu"


def run_fmu_container(
    ssp: Path | str,
    folder: Path | str,
    stop: float | None = None,
    variables: Iterable[str] | None = None,
    fmi_version: int = 2,
) -> pd.DataFrame:
    """Run the package as an FMU Container (:func:`fmu_container`) in fmpy
    (``simulate_fmu`` on the package's step): rows at t_0..t_N.

    The container initialises its FMUs, reads every output once they are initialised (in the
    order of their links, without a pass of the inputs inside a loop of links), and then
    steps them in parallel, their outputs read after ``doStep`` and set as the next step's
    inputs: the master's :class:`LaggedJacobiAlgorithm` with one initialisation pass per block
    gives the same numbers, to the bit (docs/interop.md)."""
    from fmpy import simulate_fmu

    system, end, step, n = _plan(ssp, stop)
    fmu = fmu_container(ssp, folder, variables, fmi_version)
    result = simulate_fmu(
        str(fmu),
        start_time=system.start,
        stop_time=end,
        step_size=step,
        output_interval=step,
        output=[f"{c}.{v}" for c, v in _outputs(system, variables)],
    )
    frame = pd.DataFrame({name: result[name] for name in result.dtype.names})
    frame = frame.iloc[: n + 1].copy()
    frame["time"] = _grid(system.start, step, n)[: len(frame)]
    return frame.reset_index(drop=True)
