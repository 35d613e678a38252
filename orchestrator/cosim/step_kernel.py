"""The step loop in C (``step_kernel.c``): the coupling algorithm's transfer, extrapolation and
sweeps executed by a small compiled library, for FMI 2.0 FMUs called through their own
function pointers: one call from Python per phase of a step instead of about twenty.

The Python code of :mod:`.algorithms` stays the algorithm's definition (and runs wherever the
kernel cannot: FMI 3.0, an adapter of one's own, fmpy's call logger, no C compiler); the
kernel performs the same operations in the same order, so the results are the same bits
(``tests/test_step_kernel.py``). A :class:`KernelPlan` is the algorithm's plan (which value
goes where) as C structures over the simulators' own buffers.

The library is compiled on first use with the system C compiler (``$CC``, ``cc`` or ``gcc``)
into ``$HYDROCOSIM_CACHE_DIR/step-kernel`` (default ``~/.cache/hydrocosim``), keyed by the
source's hash; ``HYDROCOSIM_STEP_KERNEL=0`` turns it off.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fmpy.fmi1 import FMICallException

from .fmu_simulator import FMUSimulator

if TYPE_CHECKING:
    from .algorithms import CouplingAlgorithm

SOURCE = Path(__file__).with_name("step_kernel.c")
FLAGS = ("-shared", "-fPIC", "-std=c99", "-O2", "-ffp-contract=off", "-fvisibility=hidden")
"""No fused multiply-add: the products and sums round as Python's do."""
KINDS = ("get", "set", "doStep", "nan", "save", "restore")

_c_uint_p = ctypes.POINTER(ctypes.c_uint)
_c_double_p = ctypes.POINTER(ctypes.c_double)
_c_int_p = ctypes.POINTER(ctypes.c_int)


class _Block(ctypes.Structure):
    _fields_ = [
        ("component", ctypes.c_void_p),
        ("set", ctypes.c_void_p),
        ("get", ctypes.c_void_p),
        ("step", ctypes.c_void_p),
        ("no_rollback", ctypes.c_int),
        ("in_vr", _c_uint_p),
        ("n_in", ctypes.c_int),
        ("in_", _c_double_p),
        ("out_vr", _c_uint_p),
        ("n_out", ctypes.c_int),
        ("out", _c_double_p),
        ("cur", _c_double_p),
        ("prev", _c_double_p),
        ("used", _c_double_p),
        ("before", _c_double_p),
        ("kept", _c_double_p),
        ("judged", _c_int_p),
        ("n_judged", ctypes.c_int),
        ("get_state", ctypes.c_void_p),
        ("free_state", ctypes.c_void_p),
        ("set_state", ctypes.c_void_p),
        ("state", ctypes.POINTER(ctypes.c_void_p)),
        ("state_reuse", ctypes.c_int),
    ]


class _Link(ctypes.Structure):
    _fields_ = [
        ("target", ctypes.c_int),
        ("target_index", ctypes.c_int),
        ("source", ctypes.c_int),
        ("source_index", ctypes.c_int),
    ]


class _Read(ctypes.Structure):
    _fields_ = [
        ("block", ctypes.c_int),
        ("vr", _c_uint_p),
        ("n", ctypes.c_int),
        ("positions", _c_int_p),
        ("values", _c_double_p),
        ("covered", ctypes.c_int),
    ]


class _Plan(ctypes.Structure):
    _fields_ = [
        ("n_blocks", ctypes.c_int),
        ("blocks", ctypes.POINTER(_Block)),
        ("n_pre", ctypes.c_int),
        ("pre", ctypes.POINTER(_Read)),
        ("transfer_start", _c_int_p),
        ("transfer", ctypes.POINTER(_Link)),
        ("derivative_start", _c_int_p),
        ("derivative", ctypes.POINTER(_Link)),
        ("fresh_start", _c_int_p),
        ("fresh", ctypes.POINTER(_Link)),
        ("after", ctypes.POINTER(_Read)),
        ("fail_block", ctypes.c_int),
        ("fail_kind", ctypes.c_int),
        ("fail_status", ctypes.c_int),
    ]


def _cache_dir() -> Path:
    base = os.environ.get("HYDROCOSIM_CACHE_DIR")
    if base:
        return Path(base) / "step-kernel"
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return cache / "hydrocosim" / "step-kernel"


def _compiler() -> str | None:
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return name
    return None


_LIBRARY: list[Any] = []  # [library or None] once tried


def library() -> Any | None:
    """The compiled kernel (compiled now if missing), or ``None`` where it cannot be had."""
    if _LIBRARY:
        return _LIBRARY[0]
    lib = None
    if os.environ.get("HYDROCOSIM_STEP_KERNEL", "1") != "0" and sys.platform != "win32":
        with contextlib.suppress(OSError, subprocess.SubprocessError):
            lib = _load()
    _LIBRARY[:] = [lib]
    return lib


def _load() -> Any | None:
    source = SOURCE.read_bytes()
    digest = hashlib.sha256(source + " ".join(FLAGS).encode()).hexdigest()[:16]
    path = _cache_dir() / f"step_kernel-{digest}.so"
    if not path.exists():
        compiler = _compiler()
        if compiler is None:
            return None
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
            partial = Path(tmp) / path.name
            done = subprocess.run(
                [compiler, *FLAGS, "-o", str(partial), str(SOURCE), "-lm"],
                capture_output=True,
                check=False,
                timeout=120,
            )
            if done.returncode != 0:
                return None
            os.replace(partial, path)
    lib = ctypes.CDLL(str(path))
    for name in ("hc_transfer", "hc_gauss_seidel", "hc_jacobi"):
        getattr(lib, name).restype = ctypes.c_int
    lib.hc_extrapolate.restype = None
    lib.hc_start_inputs.restype = None
    lib.hc_transfer.argtypes = (ctypes.POINTER(_Plan), ctypes.c_int)
    lib.hc_extrapolate.argtypes = (
        ctypes.POINTER(_Plan),
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_int,
    )
    lib.hc_start_inputs.argtypes = (ctypes.POINTER(_Plan),)
    lib.hc_gauss_seidel.argtypes = (
        ctypes.POINTER(_Plan),
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_int,
        ctypes.c_int,
    )
    for name in ("hc_save_states", "hc_restore_states"):
        getattr(lib, name).restype = ctypes.c_int
        getattr(lib, name).argtypes = (ctypes.POINTER(_Plan),)
    for name in ("hc_keep_history", "hc_restore_history", "hc_accept"):
        getattr(lib, name).restype = None
        getattr(lib, name).argtypes = (ctypes.POINTER(_Plan),)
    lib.hc_input_error.restype = ctypes.c_double
    lib.hc_input_error.argtypes = (
        ctypes.POINTER(_Plan),
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_int,
        _c_int_p,
    )
    lib.hc_jacobi.argtypes = (
        ctypes.POINTER(_Plan),
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_int,
        ctypes.c_int,
        _c_int_p,
    )
    return lib


def eligible(sim: Any) -> bool:
    """True for an :class:`FMUSimulator` of an FMI 2.0 FMU on its own ctypes functions, with
    none of the adapter's hot methods replaced (a subclass that changes them runs in Python)."""
    if not isinstance(sim, FMUSimulator) or sim._fmi3 or sim._fast is None:
        return False
    if not all(isinstance(f, ctypes._CFuncPtr) for f in sim._fast):  # type: ignore[attr-defined]
        return False
    cls = type(sim)
    methods = ("write_inputs", "read_outputs", "do_step", "output_reader")
    return all(getattr(cls, m) is getattr(FMUSimulator, m) for m in methods)


def _address(f: Any) -> int:
    return int(ctypes.cast(f, ctypes.c_void_p).value or 0)


def _array(kind: Any, values: list) -> Any:
    return (kind * max(len(values), 1))(*values)


class KernelPlan:
    """The algorithm's plan as C structures (built once the blocks are instantiated)."""

    def __init__(self, alg: CouplingAlgorithm, lib: Any, sweep: dict | None) -> None:
        self.lib = lib
        self.sims: list[FMUSimulator] = [s for s in alg._sims if isinstance(s, FMUSimulator)]
        index = {s.name: i for i, s in enumerate(self.sims)}
        keep: list[Any] = []  # every ctypes object the plan points into
        blocks = (_Block * len(self.sims))()
        self.cur: dict[str, Any] = {}
        self.prev: dict[str, Any] = {}
        self.used: dict[str, Any] = {}
        self.before: dict[str, Any] = {}
        for i, sim in enumerate(self.sims):
            n = len(sim.input_names)
            cur, prev, used, before, kept = ((ctypes.c_double * max(n, 1))() for _ in range(5))
            self.cur[sim.name], self.prev[sim.name], self.used[sim.name] = cur, prev, used
            self.before[sim.name] = before
            judged = _array(ctypes.c_int, list(alg._judged.get(sim.name, [])))
            keep.extend([kept, judged])
            get, put, step = sim._fast or (None, None, None)
            b = blocks[i]
            b.component = sim._component.value
            b.set, b.get, b.step = _address(put), _address(get), _address(step)
            b.no_rollback = sim._no_rollback
            b.in_vr = ctypes.cast(sim._in_vr, _c_uint_p) if n else None
            b.n_in = n
            b.in_ = ctypes.cast(sim._in_c, _c_double_p)
            b.out_vr = ctypes.cast(sim._out_vr, _c_uint_p) if sim.output_names else None
            b.n_out = len(sim.output_names)
            b.out = ctypes.cast(sim._out_c, _c_double_p)
            b.cur, b.prev, b.used, b.before, b.kept = (
                ctypes.cast(a, _c_double_p) for a in (cur, prev, used, before, kept)
            )
            b.judged = ctypes.cast(judged, _c_int_p)
            b.n_judged = len(alg._judged.get(sim.name, []))
            if sim._state_fns is not None:
                get_state, set_state, free_state = sim._state_fns
                b.get_state, b.set_state = _address(get_state), _address(set_state)
                b.free_state = _address(free_state)
                b.state = ctypes.pointer(sim._state)
                b.state_reuse = int(sim._state_reuse)
        keep.append(blocks)

        def links(groups: list[list[tuple[int, int, int, int]]]) -> tuple[Any, Any]:
            start, flat = [0], []
            for group in groups:
                flat.extend(group)
                start.append(len(flat))
            arr = (_Link * max(len(flat), 1))(*[_Link(*x) for x in flat])
            starts = _array(ctypes.c_int, start)
            keep.extend([arr, starts])
            return starts, arr

        def read(sim: FMUSimulator, positions: list[int], covered: bool) -> _Read:
            vr = _array(ctypes.c_uint, [sim._out_vr[p] for p in positions])
            pos = _array(ctypes.c_int, positions)
            values = (ctypes.c_double * max(len(positions), 1))()
            keep.extend([vr, pos, values])
            return _Read(
                index[sim.name],
                ctypes.cast(vr, _c_uint_p),
                len(positions),
                ctypes.cast(pos, _c_int_p),
                ctypes.cast(values, _c_double_p),
                int(covered),
            )

        transfer_groups, derivative_groups = [], []
        for sim in self.sims:
            own = alg._links[sim.name]  # links into this block
            transfer_groups.append(
                [
                    (index[sim.name], lk.target_index, index[lk.source.name], lk.source_index)
                    for lk in own
                ]
            )
            derivative_groups.append(
                [
                    (index[sim.name], lk.target_index, index[lk.source.name], lk.derivative_index)
                    for lk in own
                    if lk.derivative_index >= 0
                ]
            )
        pre = [
            read(s, positions, covered)
            for s, positions, covered in alg._kernel_pre()
            if isinstance(s, FMUSimulator)
        ]
        pre_arr = (_Read * max(len(pre), 1))(*pre)
        keep.append(pre_arr)
        fresh_groups: list[list[tuple[int, int, int, int]]] = [[] for _ in self.sims]
        after = [_Read(i, None, 0, None, None, 0) for i in range(len(self.sims))]
        for name, (pairs, positions) in (sweep or {}).items():
            i = index[name]
            fresh_groups[i] = [(i, ti, index[src], si) for ti, src, si in pairs]
            if positions:
                after[i] = read(self.sims[i], positions, True)
        after_arr = (_Read * len(self.sims))(*after)
        keep.append(after_arr)
        plan = _Plan()
        plan.n_blocks = len(self.sims)
        plan.blocks = ctypes.cast(blocks, ctypes.POINTER(_Block))
        plan.n_pre = len(pre)
        plan.pre = ctypes.cast(pre_arr, ctypes.POINTER(_Read))
        plan.transfer_start, plan.transfer = links(transfer_groups)
        plan.derivative_start, plan.derivative = links(derivative_groups)
        plan.fresh_start, plan.fresh = links(fresh_groups)
        plan.after = ctypes.cast(after_arr, ctypes.POINTER(_Read))
        self.plan = plan
        self.ref = ctypes.byref(plan)
        self._keep = keep
        self._statuses = (ctypes.c_int * len(self.sims))()
        self._where = (ctypes.c_int * 2)()
        self._logs = [s.log for s in self.sims]
        self.can_save = all(s._state_fns is not None for s in self.sims)

    # -- the phases of a step --------------------------------------------------------------
    def mark(self) -> None:
        """A step begins: the FMUs' messages from here on belong to its calls."""
        for log in self._logs:
            log._mark = log.received

    def _raise(self, time: float, step: float) -> None:
        p = self.plan
        sim = self.sims[p.fail_block]
        kind = KINDS[p.fail_kind]
        if kind == "nan":
            from .simulator import check_outputs_finite

            check_outputs_finite(sim, time)
            return  # (only a value that is finite after all: nothing to raise)
        if kind == "doStep":
            sim._time = time
        function = {
            "get": "fmi2GetReal",
            "set": "fmi2SetReal",
            "doStep": "fmi2DoStep",
            "save": "fmi2GetFMUstate",
            "restore": "fmi2SetFMUstate",
        }[kind]
        what = {
            "get": "getReal",
            "set": "setReal",
            "doStep": "doStep",
            "save": "getFMUstate",
            "restore": "setFMUstate",
        }[kind]
        exc = FMICallException(function=function, status=p.fail_status)
        raise sim._fail(what, exc) from exc

    def transfer(self, time: float, fresh_reads: bool) -> None:
        if self.lib.hc_transfer(self.ref, int(fresh_reads)):
            self._raise(time, 0.0)

    def extrapolate(self, half: float, ratio: float, fresh_start: bool) -> None:
        self.lib.hc_extrapolate(self.ref, half, ratio, int(fresh_start))

    def start_inputs(self) -> None:
        self.lib.hc_start_inputs(self.ref)

    def gauss_seidel(self, time: float, step: float, linear: bool, track: bool) -> None:
        failed = self.lib.hc_gauss_seidel(self.ref, time, step, int(linear), int(track))
        t_next = time + step
        if failed:
            for sim in self.sims[: self.plan.fail_block]:
                sim._time = t_next
            self._raise(t_next if KINDS[self.plan.fail_kind] != "doStep" else time, step)
            return
        for sim in self.sims:
            sim._time = t_next

    # -- adaptive steps --------------------------------------------------------------------
    def save_states(self) -> None:
        for log in self._logs:
            log._mark = log.received
        if self.lib.hc_save_states(self.ref):
            self._raise(self.sims[self.plan.fail_block]._time, 0.0)

    def restore_states(self) -> None:
        if self.lib.hc_restore_states(self.ref):
            self._raise(self.sims[self.plan.fail_block]._time, 0.0)

    def keep_history(self) -> None:
        self.lib.hc_keep_history(self.ref)

    def restore_history(self) -> None:
        self.lib.hc_restore_history(self.ref)

    def accept(self) -> None:
        self.lib.hc_accept(self.ref)

    def input_error(
        self, rtol: float, atol: float, step: float, step_before: float, curve: bool
    ) -> tuple[float, str]:
        where = self._where
        worst = self.lib.hc_input_error(self.ref, rtol, atol, step, step_before, int(curve), where)
        if where[0] < 0:
            return worst, ""
        sim = self.sims[where[0]]
        return worst, f"{sim.name}.{sim.input_names[where[1]]}"

    def jacobi(self, time: float, step: float, linear: bool, track: bool) -> list[Any]:
        """The failures of the blocks' steps (the algorithm raises them together)."""
        st = self._statuses
        failed = self.lib.hc_jacobi(self.ref, time, step, int(linear), int(track), st)
        failures = []
        if failed:
            if KINDS[self.plan.fail_kind] == "set":
                self._raise(time, step)
            for i, sim in enumerate(self.sims):
                if st[i]:
                    sim._time = time
                    exc = FMICallException(function="fmi2DoStep", status=st[i])
                    failures.append(sim._fail("doStep", exc))
                else:
                    sim._time = time + step
            return failures
        for sim in self.sims:
            sim._time = time + step
        return failures


def build_plan(alg: CouplingAlgorithm, sweep: dict | None = None) -> KernelPlan | None:
    """The kernel's plan of ``alg`` if every block can run in it, else ``None``."""
    if not alg._sims or not all(eligible(s) for s in alg._sims):
        return None
    lib = library()
    if lib is None:
        return None
    return KernelPlan(alg, lib, sweep)
