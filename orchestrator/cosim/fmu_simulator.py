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
        # (getReal, setReal, doStep) as ctypes functions of their own (doStep None for FMI 3.0:
        # fmpy's), called with the prepared arguments below; None: fmpy's methods throughout
        self._fast: tuple | None = None
        self._get_args: tuple = ()
        self._set_args: tuple = ()
        self._component: Any = None  # the instance as a ctypes void pointer
        # the FMU state kept by save_state, and (get, set, free) as ctypes functions
        self._state = ctypes.c_void_p()
        self._state_fns: tuple | None = None
        self._state_reuse = not (self.model.generation_tool or "").lower().startswith("pythonfmu")
        # doStep's noSetFMUStatePriorToCurrentPoint: false if the master may go back
        self._no_rollback = 1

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
        # the same memory, read and written one float at a time by the coupling
        self.input_values, self.output_values = self._in_c, self._out_c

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
            self._prepare_calls()
            self._no_rollback = 0 if self.may_restore else 1
            self._state_fns = self._state_functions()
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
        """fmi2GetReal/SetReal/DoStep (fmi3GetFloat64/SetFloat64) as ctypes functions of their
        own, for the prepared arguments of :meth:`_prepare_calls`: the same C calls as fmpy's,
        without converting every argument against declared pointer types (about a third of
        the cost), and the same FMICallException above Warning. ``None`` with an fmpy call
        logger (which logs fmpy's own calls) or where fmpy keeps no library handle."""
        fmu = self._fmu
        dll = getattr(fmu, "dll", None)
        if getattr(fmu, "fmiCallLogger", None) is not None or dll is None:
            return None
        prefix, real = ("fmi3", "Float64") if self._fmi3 else ("fmi2", "Real")
        try:
            get, put = dll[f"{prefix}Get{real}"], dll[f"{prefix}Set{real}"]
            step = None if self._fmi3 else dll["fmi2DoStep"]
        except (AttributeError, KeyError, TypeError):
            return None
        for f in (get, put):
            f.restype, f.argtypes = ctypes.c_int, None  # arguments are ctypes objects already
        if step is not None:
            step.restype = ctypes.c_int
            step.argtypes = (ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)
        return get, put, step

    def _prepare_calls(self) -> None:
        """The arguments of the hot calls as ctypes objects, made once per instance."""
        comp = ctypes.c_void_p(self._fmu.component)
        self._component = comp
        nin, nout = ctypes.c_size_t(len(self.input_names)), ctypes.c_size_t(len(self.output_names))
        extra_in, extra_out = ((nin,), (nout,)) if self._fmi3 else ((), ())
        self._set_args = (comp, self._in_vr, nin, self._in_c, *extra_in)
        self._get_args = (comp, self._out_vr, nout, self._out_c, *extra_out)

    def _call_name(self, slot: int) -> str:
        if self._fmi3:
            return ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep")[slot]
        return ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")[slot]

    def write_inputs(self) -> None:
        if not self.input_names:
            return
        try:
            fast = self._fast
            if fast is not None:
                status = fast[1](*self._set_args)
                if status > 1:
                    raise FMICallException(function=self._call_name(1), status=status)
                return
            fmu = self._fmu
            n = len(self.input_names)
            if self._fmi3:
                fmu.fmi3SetFloat64(fmu.component, self._in_vr, n, self._in_c, n)
            else:
                fmu.fmi2SetReal(fmu.component, self._in_vr, n, self._in_c)
        except Exception as exc:
            raise self._fail("setReal", exc) from exc

    def read_outputs(self) -> None:
        if not self.output_names:
            return
        try:
            fast = self._fast
            if fast is not None:
                status = fast[0](*self._get_args)
                if status > 1:
                    raise FMICallException(function=self._call_name(0), status=status)
                return
            fmu = self._fmu
            n = len(self.output_names)
            if self._fmi3:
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
        size = ctypes.c_size_t(n)

        def read() -> None:
            fmu = self._fmu
            try:
                fast = self._fast
                if fast is not None:
                    extra = (size,) if self._fmi3 else ()
                    status = fast[0](self._component, vrs, size, values, *extra)
                    if status > 1:
                        raise FMICallException(function=self._call_name(0), status=status)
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
        log = self.log
        log._mark = log.received  # log.begin_call(), without the call in the hot loop
        try:
            fast = self._fast
            if fast is not None and fast[2] is not None:
                status = fast[2](self._component, time, step, self._no_rollback)
                if status > 1:
                    raise FMICallException(function="fmi2DoStep", status=status)
                self._time = time + step  # a failing getReal/setReal is at the new point
                return
            result = self._fmu.doStep(
                time, step, noSetFMUStatePriorToCurrentPoint=self._no_rollback
            )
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

    # -- the FMU state (adaptive steps) ------------------------------------------------------
    @property
    def can_save_state(self) -> bool:
        return self.model.can_get_and_set_state

    def _state_functions(self) -> tuple | None:
        """fmi2/fmi3 Get/Set/FreeFMUstate as ctypes functions, for an FMU that declares
        them (``None`` otherwise)."""
        dll = getattr(self._fmu, "dll", None)
        if dll is None or not self.can_save_state:
            return None
        names = (
            ("GetFMUState", "SetFMUState", "FreeFMUState")
            if self._fmi3
            else (
                "GetFMUstate",
                "SetFMUstate",
                "FreeFMUstate",
            )
        )
        prefix = "fmi3" if self._fmi3 else "fmi2"
        try:
            fns = tuple(dll[prefix + n] for n in names)
        except (AttributeError, KeyError, TypeError):
            return None
        for f in fns:
            f.restype, f.argtypes = ctypes.c_int, None
        return fns

    def _state_call(self, slot: int, *args: Any) -> None:
        fns = self._state_fns
        what = ("getFMUstate", "setFMUstate", "freeFMUstate")[slot]
        try:
            if fns is None:
                raise ModelError(f"{self.name}: the FMU cannot get and set its state")
            status = fns[slot](self._component, *args)
            if status > 1:
                prefix = "fmi3" if self._fmi3 else "fmi2"
                raise FMICallException(function=prefix + what[0].upper() + what[1:], status=status)
        except ModelError:
            raise
        except Exception as exc:
            raise self._fail(what, exc) from exc

    def save_state(self) -> None:
        """``fmi2GetFMUstate`` into the one slot of this simulator. The FMI standard lets an
        FMU overwrite a state handed back to it; pythonfmu's FMUs allocate a new one instead
        (the old one would leak), so theirs is freed first."""
        self.log.begin_call()
        if self._state.value and not self._state_reuse:
            self._state_call(2, ctypes.byref(self._state))
            self._state.value = None
        self._state_call(0, ctypes.byref(self._state))

    def restore_state(self) -> None:
        """``fmi2SetFMUstate`` from the slot (kept: a step may be repeated more than once)."""
        self.log.begin_call()
        if not self._state.value:
            raise ModelError(f"{self.name}: no FMU state was saved to restore")
        self._state_call(1, self._state)

    def _free_state(self) -> None:
        if self._state.value and self._state_fns is not None and self._worst < 3:
            with contextlib.suppress(Exception):
                self._state_fns[2](self._component, ctypes.byref(self._state))
        self._state = ctypes.c_void_p()

    def _end_instance(self, fmu: Any, *, unload: bool) -> None:
        """End the instantiated ``fmu`` as the FMI state machine allows after the worst
        status it returned: after OK, Warning or Discard terminate and free it (and, with
        ``unload``, unload its library: fmpy's ``freeInstance``); after Error only free it;
        after Fatal no call at all. After Error or Fatal the library stays loaded for good
        (:data:`_KEPT_LOADED`). A saved FMU state is freed first."""
        self._free_state()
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
