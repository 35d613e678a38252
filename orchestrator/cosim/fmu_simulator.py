"""The FMU adapter: a co-simulation FMU (FMI 2.0 or 3.0) as a :class:`Simulator`, driven
through fmpy's ``FMU2Slave`` or ``FMU3Slave`` (chosen from the model description's
``fmiVersion``).

The bound inputs and outputs live in preallocated ctypes arrays, shared with the numpy buffers
of :class:`~hydrocosim.cosim.simulator.Simulator`, so that the hot loop allocates nothing; for
FMI 2.0 the three hot calls go to fmpy's ctypes functions directly. The FMU's messages are kept
in an :class:`~hydrocosim.cosim.fmi_logging.FMULog`; a failing call becomes an
:class:`~hydrocosim.errors.FMUError` quoting them.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException

from ..errors import FMUError, ModelError
from .fmi_logging import FMULog, fmi2_callbacks, fmi3_logger, status_name
from .fmu_library import load_fmu, remove_extracted
from .model import (
    ModelInfo,
    binary_member,
    check_fmu_archive,
    parameter_calls,
    read_model_info,
)
from .simulator import ParameterValue, Simulator

CONVERSIONS: dict[str, Callable[[Any], Any]] = {
    "real": float,
    "float64": float,
    "float32": float,
    "boolean": bool,
    "string": str,
}
"""Python type of the values of each fmpy setter (``set<Type>``); ``int`` for the others."""

_KEPT_LOADED: list[tuple[object, object]] = []
"""FMUs (and their callbacks) that failed with Error/Fatal: kept alive, library loaded."""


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
        self.log = FMULog(log_lines)
        """The FMU's log."""
        self.messages = self.log.messages
        """The FMU's last log messages (``[STATUS] category: text``, one line each)."""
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
        self.log.add(status, category, message)

    def _make_callbacks(self) -> Any:
        return fmi3_logger(self.log) if self._fmi3 else fmi2_callbacks(self.log)

    def last_message(self) -> str | None:
        """The FMU's most recent log message, if any."""
        return self.log.last()

    def call_messages(self) -> list[str]:
        """The messages the FMU logged during its current (or last) call."""
        return self.log.call_messages()

    def _fail(self, what: str, exc: Exception) -> FMUError:
        status = None
        if isinstance(exc, FMICallException):
            status = status_name(exc.status)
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
        self.log.begin_call()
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
        self.log.begin_call()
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
        self.log.begin_call()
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
            remove_extracted(self._unzipdir)
            self._unzipdir = None
