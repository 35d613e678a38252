"""Simulators: the FMUs as the master sees them (libcosim's *slave* role).

:class:`Simulator` is the adapter interface the coupling algorithms use: bound input and output
buffers (float64 numpy arrays), one batched ``write_inputs``/``read_outputs`` call each, and
``do_step``. :class:`FMUSimulator` implements it over fmpy's ``FMU2Slave`` or ``FMU3Slave``
(chosen from the model description's ``fmiVersion``), with preallocated ctypes arrays so that
the hot loop allocates nothing. Tests implement it with small Python functions instead.

Call order: ``bind`` → ``setup`` (instantiate, set up, parameters, enter initialisation) →
any number of ``write_inputs``/``read_outputs`` → ``exit_initialization`` →
(``write_inputs``, ``do_step``, ``read_outputs``)* → ``close``.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import hashlib
import importlib
import os
import shutil
import sys
import threading
import weakref
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import extract
from fmpy.fmi1 import FMICallException

from ..errors import FMUError, ModelError
from .model import (
    ModelInfo,
    binary_member,
    check_fmu_archive,
    parameter_calls,
    read_model_info,
)

ParameterValue = float | int | bool | str | tuple[float, ...]
"""Value of an FMU parameter set before initialisation."""

CONVERSIONS: dict[str, Callable[[Any], Any]] = {
    "real": float,
    "float64": float,
    "float32": float,
    "boolean": bool,
    "string": str,
}
"""Python type of the values of each fmpy setter (``set<Type>``); ``int`` for the others."""

STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")

_KEPT_LOADED: list[tuple[object, object]] = []
"""FMUs (and their callbacks) that failed with Error/Fatal: kept alive, library loaded."""

_LOG_TARGETS: weakref.WeakValueDictionary[int, FMUSimulator] = weakref.WeakValueDictionary()
"""FMI 2.0 simulators by the key passed as ``componentEnvironment``: fmpy's logger proxy keeps
one callback for the whole process (the last one registered), so every FMU's messages arrive
there and are sent on to the simulator they belong to by this key."""
_LOG_KEYS = iter(range(1, 1 << 62))
_PROXIED_LOGGER: list[object] = []
"""The callbacks whose Python logger fmpy's proxy calls (the last registered)."""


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


class FMUSimulator(Simulator):
    """A co-simulation FMU (FMI 2.0 or 3.0) driven through fmpy."""

    def __init__(
        self, name: str, path: Path, log_lines: int = 20, model: ModelInfo | None = None
    ) -> None:
        path = Path(path)
        super().__init__(name, model if model is not None else read_model_info(path))
        if model is None:  # a model handed over (a cache) was checked when it was read
            binary = binary_member(self.model)
            if binary not in check_fmu_archive(path):  # before anything is instantiated
                raise ModelError(
                    f"FMU {path} has no binary for this platform ({binary}); it cannot run here"
                )
        self.path = path
        """The ``.fmu`` file."""
        self.messages: deque[str] = deque(maxlen=log_lines)
        """The FMU's last log messages (``[STATUS] category: text``, one line each)."""
        self._n_logged = 0  # messages received so far
        self._mark = 0  # ... when the current FMU call began
        self._log_key = next(_LOG_KEYS)
        self._fmi3 = self.model.fmi_version.startswith("3.")
        self._unzipdir: str | None = None
        self._fmu: Any = None  # fmpy's FMU2Slave or FMU3Slave (untyped), None when closed
        self._time = 0.0
        self._instantiated = False
        self._worst = 0  # worst FMI status seen: 2 discard, 3 error, 4 fatal
        self._callbacks: Any = None
        # ctypes arrays of value references and values, allocated by _allocate
        self._in_vr: Any = None
        self._out_vr: Any = None
        self._in_c: Any = None
        self._out_c: Any = None
        self._fast: tuple | None = None  # FMI 2.0: (getReal, setReal, doStep) C functions

    # -- buffers ---------------------------------------------------------------------------
    def _allocate(self) -> None:
        vr_type = ctypes.c_uint32 if self._fmi3 else ctypes.c_uint
        nin, nout = len(self.input_names), len(self.output_names)
        self._in_vr = (vr_type * nin)(
            *[self.model.variables[n].value_reference for n in self.input_names]
        )
        self._out_vr = (vr_type * nout)(
            *[self.model.variables[n].value_reference for n in self.output_names]
        )
        self._in_c = (ctypes.c_double * max(nin, 1))()
        self._out_c = (ctypes.c_double * max(nout, 1))()
        # numpy views sharing memory with the ctypes arrays: no copy per call
        self.inputs = np.ctypeslib.as_array(self._in_c)[:nin]
        self.outputs = np.ctypeslib.as_array(self._out_c)[:nout]

    # -- logging ---------------------------------------------------------------------------
    def _log(self, status: int, category: bytes | None, message: bytes | None) -> None:
        label = STATUS_NAMES[status].upper() if 0 <= status < len(STATUS_NAMES) else str(status)
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        # one line: a pythonfmu exception report spans two, a traceback more
        self.messages.append(" ".join(f"[{label}] {cat}: {text}".split()))
        self._n_logged += 1

    def _make_callbacks(self):
        if self._fmi3:
            from fmpy.fmi3 import fmi3LogMessageCallback

            def log3(_env, status, category, message) -> None:
                self._log(status, category, message)

            return fmi3LogMessageCallback(log3)
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        def log2(env, _instance, status, category, message) -> None:
            target = _LOG_TARGETS.get(env) if env else None
            (target or self)._log(status, category, message)

        _LOG_TARGETS[self._log_key] = self
        callbacks = fmi2CallbackFunctions()
        callbacks.componentEnvironment = self._log_key
        callbacks.logger = fmi2CallbackLoggerTYPE(log2)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(callbacks))
            # the proxy now calls this Python logger for every FMU: keep it alive until the
            # next one replaces it, even once this simulator is gone
            _PROXIED_LOGGER[:] = [callbacks]
        except Exception:
            pass
        return callbacks

    def last_message(self) -> str | None:
        """The FMU's most recent log message, if any."""
        return self.messages[-1] if self.messages else None

    def call_messages(self) -> list[str]:
        """The messages the FMU logged during its current (or last) call."""
        n = min(self._n_logged - self._mark, len(self.messages))
        return list(self.messages)[len(self.messages) - n :] if n > 0 else []

    def _fail(self, what: str, exc: Exception) -> FMUError:
        status = None
        if isinstance(exc, FMICallException):
            status = STATUS_NAMES[exc.status] if 0 <= exc.status < 6 else str(exc.status)
            reason = f"{exc.function} returned {status}"
            self._worst = max(self._worst, exc.status)
        else:
            reason = f"{what} raised {type(exc).__name__}: {exc}"
            self._worst = max(self._worst, 3)
        # every message of the failing call: pythonfmu may log the reason, then a bare
        # "Fatal py exception encountered ... unknown error" for the exception itself
        last = self.last_message()
        msgs = self.call_messages() or ([last] if last is not None else [])
        if msgs:
            reason += f" (FMU log: {' | '.join(msgs[-3:])})"
        return FMUError(self.name, self._time, reason, status=status)

    # -- life cycle ------------------------------------------------------------------------
    def _load(self):
        """Extract the FMU and load its shared library: the fmpy slave object, not yet
        instantiated (:class:`ModelError` if either fails)."""
        self._unzipdir, fmu = load_fmu(self.path, self.model, self.name)
        return fmu

    def setup(
        self, start_time: float, stop_time: float, parameters: Mapping[str, ParameterValue]
    ) -> None:
        self._time = start_time
        self._mark = self._n_logged
        self._fmu = self._load()
        self._callbacks = self._make_callbacks()
        try:
            if self._fmi3:
                self._fmu.instantiate(loggingOn=True, logMessage=self._callbacks)
            else:
                self._fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
                self._fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
            self._instantiated = True
            self._fast = self._fast_functions()
            self._set_parameters(parameters)
            if self._fmi3:
                self._fmu.enterInitializationMode(startTime=start_time, stopTime=stop_time)
            else:
                self._fmu.enterInitializationMode()
        except FMUError:
            raise
        except Exception as exc:
            raise self._fail("initialisation", exc) from exc

    def _set_parameters(self, parameters: Mapping[str, ParameterValue]) -> None:
        fmu = self._fmu
        for setter, vrs, values, names in parameter_calls(self.model, parameters, self.name):
            kind = setter[3:].lower()
            convert: Callable[[Any], Any] = CONVERSIONS.get(kind, int)
            if not hasattr(fmu, setter):
                raise ModelError(f"{self.name}: cannot set a parameter of type {kind}")
            try:
                getattr(fmu, setter)(vrs, [convert(v) for v in values])
            except FMICallException as exc:
                raise FMUError(
                    self.name, self._time, f"setting parameters {', '.join(names)} failed ({exc})"
                ) from exc

    def exit_initialization(self) -> None:
        self._mark = self._n_logged
        try:
            # FMI 3.0 co-simulation without event mode is in step mode after this call
            self._fmu.exitInitializationMode()
        except Exception as exc:
            raise self._fail("exitInitializationMode", exc) from exc

    # -- hot loop --------------------------------------------------------------------------
    def _fast_functions(self) -> tuple | None:
        """FMI 2.0: fmpy's ctypes functions fmi2GetReal/SetReal/DoStep, called without fmpy's
        per-call wrapper (the same C calls, the same FMICallException above Warning); ``None``
        for FMI 3.0, with an fmpy call logger, or where fmpy keeps no such table."""
        fmu = self._fmu
        table = getattr(fmu, "_functions", None)
        if self._fmi3 or getattr(fmu, "fmiCallLogger", None) is not None or not table:
            return None
        try:
            return table["fmi2GetReal"], table["fmi2SetReal"], table["fmi2DoStep"]
        except (KeyError, TypeError):
            return None

    def write_inputs(self) -> None:
        n = len(self.input_names)
        if not n:
            return
        fmu = self._fmu
        try:
            if self._fast is not None:
                status = self._fast[1](fmu.component, self._in_vr, n, self._in_c)
                if status > 1:
                    raise FMICallException(function="fmi2SetReal", status=status)
            elif self._fmi3:
                fmu.fmi3SetFloat64(fmu.component, self._in_vr, n, self._in_c, n)
            else:
                fmu.fmi2SetReal(fmu.component, self._in_vr, n, self._in_c)
        except Exception as exc:
            raise self._fail("setReal", exc) from exc

    def read_outputs(self) -> None:
        n = len(self.output_names)
        if not n:
            return
        fmu = self._fmu
        try:
            if self._fast is not None:
                status = self._fast[0](fmu.component, self._out_vr, n, self._out_c)
                if status > 1:
                    raise FMICallException(function="fmi2GetReal", status=status)
            elif self._fmi3:
                fmu.fmi3GetFloat64(fmu.component, self._out_vr, n, self._out_c, n)
            else:
                fmu.fmi2GetReal(fmu.component, self._out_vr, n, self._out_c)
        except Exception as exc:
            raise self._fail("getReal", exc) from exc

    def output_reader(self, indices: Sequence[int]) -> Callable[[], None]:
        """One batched get of the outputs at ``indices`` into :attr:`outputs`."""
        indices = [int(i) for i in indices]
        if sorted(indices) == list(range(len(self.output_names))):
            return self.read_outputs
        vr_type = ctypes.c_uint32 if self._fmi3 else ctypes.c_uint
        n = len(indices)
        vrs = (vr_type * n)(*[self._out_vr[i] for i in indices])
        values = (ctypes.c_double * max(n, 1))()
        out_c, pairs = self._out_c, list(enumerate(indices))

        def read() -> None:
            fmu = self._fmu
            try:
                if self._fast is not None:
                    status = self._fast[0](fmu.component, vrs, n, values)
                    if status > 1:
                        raise FMICallException(function="fmi2GetReal", status=status)
                elif self._fmi3:
                    fmu.fmi3GetFloat64(fmu.component, vrs, n, values, n)
                else:
                    fmu.fmi2GetReal(fmu.component, vrs, n, values)
            except Exception as exc:
                raise self._fail("getReal", exc) from exc
            for j, i in pairs:
                out_c[i] = values[j]

        return read

    def do_step(self, time: float, step: float) -> None:
        self._time = time
        self._mark = self._n_logged
        try:
            if self._fast is not None:
                fmu = self._fmu
                status = self._fast[2](fmu.component, time, step, 1)  # noSetFMUStatePrior...
                if status > 1:
                    raise FMICallException(function="fmi2DoStep", status=status)
                self._time = time + step  # a failing getReal/setReal is at the new point
                return
            result = self._fmu.doStep(time, step)
        except Exception as exc:
            raise self._fail("doStep", exc) from exc
        if self._fmi3 and result is not None and result[1]:
            raise FMUError(
                self.name,
                time,
                "the FMU requested to terminate the simulation"
                + (f" (FMU log: {self.last_message()})" if self.messages else ""),
            )
        self._time = time + step  # a failing getReal/setReal is at the new point

    def _end_instance(self, fmu: Any, *, unload: bool) -> None:
        """End the instantiated ``fmu`` as the FMI state machine allows after the worst
        status it returned: after OK, Warning or Discard terminate and free it (and, with
        ``unload``, unload its library: fmpy's ``freeInstance``); after Error only free it;
        after Fatal no call at all. After Error or Fatal the library stays loaded for good
        (:data:`_KEPT_LOADED`)."""
        if self._worst < 3:
            with contextlib.suppress(Exception):
                fmu.terminate()
        if self._worst < 3 and unload:
            with contextlib.suppress(Exception):
                fmu.freeInstance()  # also unloads the library
        elif self._worst <= 3:
            free = fmu.fmi3FreeInstance if self._fmi3 else fmu.fmi2FreeInstance
            with contextlib.suppress(Exception):
                free(fmu.component)
        if self._worst >= 3:
            _KEPT_LOADED.append((fmu, self._callbacks))

    def close(self) -> None:
        """Terminate and free the instance as the FMI state machine allows.

        After Discard (or success): terminate, free the instance, unload the library. After
        Error: only free the instance. After Fatal: no further call at all. After Error or
        Fatal the shared library stays loaded: unloading a pythonfmu library whose slave raised
        can crash the interpreter later (objects of the failed call outlive the library).
        """
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            if not self._instantiated:
                with contextlib.suppress(Exception):
                    fmu.freeLibrary()
            else:
                self._end_instance(fmu, unload=True)
        if self._unzipdir:
            # a pythonfmu FMU put its resources folder on the host's sys.path: take it off
            _take_off_sys_path(str(self._unzipdir))
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None


def load_fmu(path: Path, model: ModelInfo, instance_name: str) -> tuple[str, Any]:
    """Extract ``path`` into a temporary folder and load its shared library through fmpy.

    Returns the folder and the fmpy slave object (``FMU2Slave`` or ``FMU3Slave``, chosen
    from the model description), not yet instantiated; :class:`ModelError` if either fails.
    """
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    try:
        unzipdir = extract(str(path))
    except Exception as exc:
        raise ModelError(f"cannot extract {path}: {exc}") from exc
    cls = FMU3Slave if model.fmi_version.startswith("3.") else FMU2Slave
    _import_host_pythonfmu(model.generation_tool)
    try:
        fmu = cls(
            guid=model.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=model.model_identifier,
            instanceName=instance_name,
        )
    except Exception as exc:
        shutil.rmtree(unzipdir, ignore_errors=True)
        raise ModelError(f"cannot load the binary of {path} for this platform: {exc}") from exc
    return unzipdir, fmu


def _take_off_sys_path(folder: str | Path) -> None:
    """Remove ``folder`` and anything under it from ``sys.path`` (a pythonfmu FMU puts its
    extracted resources folder there when instantiated)."""
    root = str(folder)
    sys.path[:] = [p for p in sys.path if not (isinstance(p, str) and p.startswith(root))]


def file_digest(path: Path) -> str:
    """SHA-256 of a file's content (hex)."""
    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass
class LoadedFMU:
    """An FMU extracted and its shared library loaded once, for instances made one at a time
    (:class:`FMUCache`)."""

    path: Path
    """The ``.fmu`` file."""
    digest: str
    """SHA-256 of its content when it was loaded."""
    model: ModelInfo
    """Its model description."""
    unzipdir: str
    """Folder it was extracted into (removed by :meth:`FMUCache.clear`)."""
    fmu: Any
    """The fmpy slave object, library loaded."""
    in_use: bool = False
    """An instance of it is alive (between ``setup`` and ``close`` of a simulator)."""
    instances: int = 0
    """Instances made of it so far."""


class FMUCache:
    """Extracted and loaded FMUs of one process, reused across runs.

    Each FMU file is extracted and its shared library loaded once (keyed by its resolved path
    and content hash: a file rebuilt in place is loaded anew); every run makes a fresh
    instance of it (``fmi2Instantiate``/``fmi3Instantiate`` on the loaded library) and frees
    that instance at the end (``fmi2FreeInstance``), keeping the library. A run therefore
    starts from the same state as with a freshly loaded FMU, without the cost of extracting
    and loading it.

    At most one instance of a cached FMU is alive at a time: a second simulator asking for an
    FMU whose instance is still alive gets :class:`ModelError` (an FMU run in the host
    interpreter, such as a pythonfmu FMU, must not have two instances of one model in a
    thread). An FMU whose instance failed with Error or Fatal is dropped from the cache and
    its library kept loaded, as :meth:`FMUSimulator.close` does; the next run loads it anew.

    Use it as the simulator factory of an execution: ``factory = FMUCache(); sim =
    factory(name, path)``. :func:`process_fmu_cache` is the cache of the current process.
    """

    def __init__(self) -> None:
        self._entries: dict[tuple[str, str], LoadedFMU] = {}
        self._digests: dict[str, tuple[tuple[int, int, int], str]] = {}
        self._models: dict[tuple[str, str], ModelInfo] = {}
        self._lock = threading.Lock()
        self.loads = 0
        """FMUs extracted and loaded so far."""
        self.reuses = 0
        """Instances made on an already loaded FMU so far."""

    def __call__(self, name: str, path: Path) -> CachedFMUSimulator:
        """A simulator of block ``name`` over the FMU at ``path`` (a simulator factory)."""
        return CachedFMUSimulator(name, Path(path), self)

    def key(self, path: Path) -> tuple[str, str]:
        """(resolved path, content hash) of an FMU file; the hash is recomputed only when the
        file's size, modification time or inode changed."""
        resolved = str(Path(path).resolve())
        st = os.stat(resolved)
        stamp = (st.st_size, st.st_mtime_ns, st.st_ino)
        known = self._digests.get(resolved)
        if known is None or known[0] != stamp:
            known = (stamp, file_digest(Path(resolved)))
            self._digests[resolved] = known
        return resolved, known[1]

    def model(self, path: Path) -> ModelInfo:
        """The model description of an FMU file (read once per content)."""
        key = self.key(path)
        model = self._models.get(key)
        if model is None:
            model = self._models[key] = read_model_info(Path(key[0]))
        return model

    def acquire(self, path: Path, model: ModelInfo, instance_name: str) -> LoadedFMU:
        """The loaded FMU of ``path`` for a new instance named ``instance_name`` (loaded now
        if it is not yet); :class:`ModelError` if an instance of it is still alive."""
        key = self.key(path)
        with self._lock:
            entry = self._entries.get(key)
            if entry is not None and entry.in_use:
                raise ModelError(
                    f"{path}: an instance of this FMU is still alive in this process; "
                    "expected one instance at a time"
                )
            if entry is None:
                unzipdir, fmu = load_fmu(Path(key[0]), model, instance_name)
                entry = LoadedFMU(Path(key[0]), key[1], model, unzipdir, fmu)
                self._entries[key] = entry
                self.loads += 1
            else:
                self.reuses += 1
            entry.in_use = True
            entry.instances += 1
            entry.fmu.instanceName = instance_name  # fmpy passes it to the next instantiate
            return entry

    def release(self, entry: LoadedFMU, healthy: bool) -> None:
        """The instance of ``entry`` is freed; an unhealthy FMU (its instance failed with
        Error or Fatal) leaves the cache, its library loaded but no longer used."""
        with self._lock:
            entry.in_use = False
            if not healthy:
                key = (str(entry.path), entry.digest)
                if self._entries.get(key) is entry:
                    del self._entries[key]
                _take_off_sys_path(entry.unzipdir)
                shutil.rmtree(entry.unzipdir, ignore_errors=True)

    def __len__(self) -> int:
        return len(self._entries)

    def clear(self) -> None:
        """Unload every FMU that has no live instance and remove its extracted folder."""
        with self._lock:
            for key, entry in list(self._entries.items()):
                if entry.in_use:
                    continue
                with contextlib.suppress(Exception):
                    entry.fmu.freeLibrary()
                _take_off_sys_path(entry.unzipdir)
                shutil.rmtree(entry.unzipdir, ignore_errors=True)
                del self._entries[key]


class CachedFMUSimulator(FMUSimulator):
    """An :class:`FMUSimulator` whose FMU comes from an :class:`FMUCache`: ``setup`` makes a
    new instance on the library loaded once, ``close`` frees the instance and keeps the
    library (after Error or Fatal the FMU leaves the cache, see :meth:`FMUSimulator.close`)."""

    def __init__(self, name: str, path: Path, cache: FMUCache, log_lines: int = 20) -> None:
        super().__init__(name, path, log_lines, model=cache.model(path))
        self.cache = cache
        """The cache the FMU comes from."""
        self._entry: LoadedFMU | None = None

    def _load(self):
        self._entry = self.cache.acquire(self.path, self.model, self.name)
        return self._entry.fmu

    def close(self) -> None:
        """Terminate and free the instance as the FMI state machine allows; keep the library
        loaded for the next instance unless the FMU failed with Error or Fatal."""
        entry, self._entry = self._entry, None
        fmu, self._fmu = self._fmu, None
        if entry is None or fmu is None:
            return
        healthy = self._worst < 3
        if self._instantiated:
            self._end_instance(fmu, unload=False)
        self._instantiated = False
        self._worst = 0
        # the next instance puts the resources folder on sys.path again
        _take_off_sys_path(entry.unzipdir)
        self.cache.release(entry, healthy)


_PROCESS_CACHE: list[tuple[int, FMUCache]] = []


def process_fmu_cache() -> FMUCache:
    """The :class:`FMUCache` of the current process (a new one in a forked child)."""
    pid = os.getpid()
    if not _PROCESS_CACHE or _PROCESS_CACHE[0][0] != pid:
        cache = FMUCache()
        _PROCESS_CACHE[:] = [(pid, cache)]
        # unload the libraries before the interpreter finalises: a pythonfmu library still
        # loaded then tears down its Python objects after Python (heap corruption at exit)
        atexit.register(cache.clear)
    return _PROCESS_CACHE[0][1]


def _import_host_pythonfmu(generation_tool: str | None) -> None:
    """Import the host's own pythonfmu (pythonfmu3) before loading an FMU made with it.

    A pythonfmu FMU runs its slave in the host interpreter: it puts its extracted resources
    folder on ``sys.path`` and imports ``pythonfmu`` from there unless the host already has it.
    Without this, the host's ``pythonfmu`` would be the FMU's temporary copy (deleted when the
    FMU is closed), which breaks a later ``pythonfmu`` build in the same process.
    """
    tool = (generation_tool or "").lower()
    name = (
        "pythonfmu3"
        if tool.startswith("pythonfmu3")
        else "pythonfmu"
        if tool.startswith("pythonfmu")
        else None
    )
    if name is not None:
        with contextlib.suppress(ImportError):
            importlib.import_module(name)
