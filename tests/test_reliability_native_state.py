"""Native FMU state that cannot crash a host: every field of a deserialised or reused state is
checked (sizes without overflow, the phase, each model's counts and switches, the parameters'
ranges), a state of another FMU is never filled in, start times and steps must be finite, and
the numbers of the closure-law and load-schedule strings are read the same way by both kinds
of FMU (never cut). The hosts are the C host (tests/native_host/host.c, an empty
environment; ``.ci/run`` runs them under ASan and UBSan) and fmpy."""

from __future__ import annotations

import ctypes
import math

import pytest
from fmpy import read_model_description
from hypothesis import given, settings
from hypothesis import strategies as st
from native_support import HcElastic, HcError, Protocol, compile_kernel, run_host

from hydrocosim.fmus.physics.governor import ClosureLaw
from hydrocosim.fmus.physics.load_schedule import LoadTable
from hydrocosim.fmus.physics.parameters import limits

D = ctypes.c_double
LAW = {"mode": "law", "formulation": "per-unit", "closure_law": "0 1; 2 0.5; 4 0"}


class HcLaw(ctypes.Structure):
    _fields_ = (
        ("n", ctypes.c_int),
        ("times", D * limits().law_points),
        ("openings", D * limits().law_points),
    )


class HcGovernor(ctypes.Structure):
    _fields_ = (
        *((n, D) for n in ("k_p", "k_i", "k_d", "T_y")),
        ("per_unit", ctypes.c_int),
        ("law_mode", ctypes.c_int),
        ("law", HcLaw),
        *((n, D) for n in ("z", "y", "time")),
    )


def state_type(fmu):
    """The ``State`` of fmus/native/c/fmu_instance.c for this FMU's variables, and the value
    references by name."""
    md = read_model_description(str(fmu))
    n = len(md.modelVariables)

    class State(ctypes.Structure):
        _fields_ = (
            ("magic", ctypes.c_ulong),
            ("phase", ctypes.c_int),
            ("start_time", D),
            ("time", D),
            ("reals", D * n),
            ("booleans", ctypes.c_int * n),
            ("inputs_version", ctypes.c_ulong),
            ("string_size", ctypes.c_size_t * n),
            ("strings", ctypes.c_void_p * n),
        )

    return State, {v.name: v.valueReference for v in md.modelVariables}


def fmus_of(native_fmus, native_fmus3, fmi):
    return native_fmus if fmi == 2 else native_fmus3


def deserialise(fmi):
    return "fmi2DeSerializeFMUstate" if fmi == 2 else "fmi3DeserializeFMUState"


def reload_run(host, fmu, p, tmp_path, patches):
    p.reload, p.patches = 0.1, patches
    return run_host(host, fmu, p, tmp_path)


@pytest.mark.parametrize("fmi", [2, 3])
def test_an_unchanged_state_reloads_and_the_run_goes_on_bit_for_bit(
    native_host, native_fmus, native_fmus3, fmi, tmp_path
):
    """The layout the corruptions below rely on: the serialised state is the State, the model
    data and the texts; reloading it changes nothing."""
    fmu = fmus_of(native_fmus, native_fmus3, fmi)["GovernorServo"]
    State, _ = state_type(fmu)
    p = Protocol(0.3, 0.01, strings=LAW, outputs=["opening", "opening_rate"])
    plain = run_host(native_host, fmu, p, tmp_path)
    run = reload_run(native_host, fmu, p, tmp_path, [])
    texts = sum(len(v.encode()) + 1 for v in ("per-unit", "law", LAW["closure_law"]))
    assert run.reloaded and run.state_size == ctypes.sizeof(State) + ctypes.sizeof(HcGovernor) + (
        texts
    )
    assert run.returncode == 0 and (run.rows == plain.rows).all()


def corrupt(native_host, fmu, p, tmp_path, patches, fmi):
    run = reload_run(native_host, fmu, p, tmp_path, patches)
    assert run.returncode == 3 and run.fails == [f"{deserialise(fmi)} 3"], (run.fails, run.logs)
    assert not run.reloaded
    return run.logs[-1]


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_state_with_a_count_beyond_its_capacity_is_refused(
    native_host, native_fmus, native_fmus3, fmi, tmp_path
):
    """GovernorServo's law length, ElasticPenstockTurbine's N_p, LoadSchedule's changes:
    changed in a valid serialised state, they used to be accepted (OK), then crash the host."""
    fmus = fmus_of(native_fmus, native_fmus3, fmi)
    State, _ = state_type(fmus["GovernorServo"])
    law_n = ctypes.sizeof(State) + HcGovernor.law.offset + HcLaw.n.offset
    p = Protocol(0.3, 0.01, strings=LAW, outputs=["opening"])
    for n in (100_000, -5, 0):
        log = corrupt(native_host, fmus["GovernorServo"], p, tmp_path, [(law_n, _int(n))], fmi)
        assert log == (
            "3 logStatusError: GovernorServo: a corrupt serialised FMU state: a closure law of "
            f"{n} points (1 to {limits().law_points})"
        )
    State, _ = state_type(fmus["ElasticPenstockTurbine"])
    n_p = ctypes.sizeof(State) + HcElastic.N_p.offset
    p = Protocol(0.3, 0.01, outputs=["head"])
    elastic = fmus["ElasticPenstockTurbine"]
    for n in (limits().moc_reaches + 1, 0):
        log = corrupt(native_host, elastic, p, tmp_path, [(n_p, _int(n))], fmi)
        assert log.endswith(f"N_p = {n} reaches (1 to {limits().moc_reaches})")
    State, _ = state_type(fmus["LoadSchedule"])
    changes = ctypes.sizeof(State) + 8  # HcLoadTable: initial, then n
    p = Protocol(0.3, 0.01, strings={"changes": "0.1 0.5"}, outputs=["load_torque"])
    log = corrupt(native_host, fmus["LoadSchedule"], p, tmp_path, [(changes, _int(5000))], fmi)
    assert log.endswith(f"a load schedule of 5000 changes (0 to {limits().load_changes})")


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_header_of_a_state_is_checked(native_host, native_fmus, native_fmus3, fmi, tmp_path):
    """The phase (it was shifted as 1 << phase), text sizes whose sum wraps around, a
    Boolean, a parameter outside its range."""
    fmus = fmus_of(native_fmus, native_fmus3, fmi)
    fmu = fmus["GovernorServo"]
    State, vr = state_type(fmu)
    p = Protocol(0.3, 0.01, strings=LAW, outputs=["opening"])
    log = corrupt(native_host, fmu, p, tmp_path, [(State.phase.offset, _int(77))], fmi)
    assert log.endswith("a corrupt serialised FMU state: phase 77 is not a phase of an instance")
    size = State.string_size.offset + 8 * vr["formulation"]
    log = corrupt(native_host, fmu, p, tmp_path, [(size, (2**64 - 1).to_bytes(8, "little"))], fmi)
    assert log.endswith("a corrupt serialised FMU state: its texts do not fill its "
                        f"{_state_size(native_host, fmu, p, tmp_path)} bytes")  # fmt: skip
    t_y = State.reals.offset + 8 * vr["T_y"]
    log = corrupt(native_host, fmu, p, tmp_path, [(t_y, _double(-1.0))], fmi)
    assert log.endswith("a corrupt serialised FMU state: parameter T_y = -1.0 is outside its range")
    shafting = fmus["Shafting"]
    State, vr = state_type(shafting)
    flag = State.booleans.offset + 4 * vr["start_on_rated_orbit"]
    p = Protocol(0.3, 0.01, outputs=["x1"])
    log = corrupt(native_host, shafting, p, tmp_path, [(flag, _int(7))], fmi)
    assert log.endswith("a corrupt serialised FMU state: Boolean start_on_rated_orbit is 7")


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_state_of_another_fmu_is_never_filled_in(
    native_host, native_fmus, native_fmus3, fmi, tmp_path
):
    """``fmi2GetFMUstate`` handed a (smaller) state that is not one of this FMU's: refused,
    nothing written into it."""
    for block in ("Shafting", "LoadSchedule", "ElasticPenstockTurbine"):
        fmu = fmus_of(native_fmus, native_fmus3, fmi)[block]
        run = run_host(native_host, fmu, Protocol(0.3, 0.01, foreign=0.1), tmp_path)
        call = "fmi2GetFMUstate" if fmi == 2 else "fmi3GetFMUState"
        assert run.returncode == 3 and run.fails == [f"{call} 3"], run.logs
        assert run.logs[-1].endswith("the FMU state to reuse is not a state of this model")


# -- times and steps ------------------------------------------------------------------------
@pytest.mark.parametrize("fmi", [2, 3])
def test_a_start_time_that_is_not_a_number_is_refused(
    native_host, native_fmus, native_fmus3, fmi, tmp_path
):
    """It gave NaN outputs with status OK (ElasticPenstockTurbine; GovernorServo with a law)."""
    fmus = fmus_of(native_fmus, native_fmus3, fmi)
    enter = "fmi2EnterInitializationMode" if fmi == 2 else "fmi3EnterInitializationMode"
    for block, strings in (("GovernorServo", LAW), ("ElasticPenstockTurbine", {})):
        for start in (math.nan, math.inf):
            p = Protocol(0.1, 0.01, strings=strings, start=start, outputs=[])
            run = run_host(native_host, fmus[block], p, tmp_path)
            assert run.returncode == 3 and run.fails == [f"{enter} 3"], (block, run.logs)
            assert run.logs[-1].endswith(
                f"the start time must be a finite number of seconds, got {start}"
            )


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_step_that_is_not_finite_is_refused(
    native_host, native_fmus, native_fmus3, fmi, tmp_path
):
    """An infinite step was accepted (LoadSchedule: OK, its clock at infinity)."""
    fmus = fmus_of(native_fmus, native_fmus3, fmi)
    do_step = "fmi2DoStep" if fmi == 2 else "fmi3DoStep"
    for block in ("LoadSchedule", "GovernorServo", "PenstockTurbine"):
        for h in (math.inf, math.nan):
            p = Protocol(0.1, 0.01, odd_step=(0.05, h), outputs=[])
            run = run_host(native_host, fmus[block], p, tmp_path)
            assert run.returncode == 3 and run.fails == [f"{do_step} 3"], (block, run.logs)
            assert "doStep needs a finite time and a finite step >= 0" in run.logs[-1]


_FAILED: list[object] = []
"""pythonfmu FMUs whose call failed: kept loaded (unloading them can crash the interpreter
later, docs/native.md), as the master's FMUSimulator keeps them."""


def test_the_pythonfmu_fmus_refuse_the_same_times_and_steps(built_fmus, tmp_path):
    """The pythonfmu FMUs (FMI 2.0, in fmpy): a NaN start time fails setupExperiment, an
    infinite step fails doStep."""
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    import hydrocosim.fmus.build as fb

    fmus = {**built_fmus, "LoadSchedule": fb.build_load_schedule(tmp_path)}
    for block in ("GovernorServo", "LoadSchedule"):
        path = fmus[block]
        md = read_model_description(str(path))
        unzipped = extract(str(path))
        for fail in ("start", "step"):
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=block)
            _FAILED.append(fmu)
            fmu.instantiate()
            if fail == "start":
                with pytest.raises(FMICallException, match="fmi2SetupExperiment"):
                    fmu.setupExperiment(startTime=math.nan)
                continue
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.doStep(0.0, 0.01)
            with pytest.raises(FMICallException, match="fmi2DoStep"):
                fmu.doStep(0.01, math.inf)


# -- the numbers of a law or a load schedule ------------------------------------------------
@pytest.fixture(scope="module")
def kernel(tmp_path_factory):
    return compile_kernel(tmp_path_factory.mktemp("kernel"))


def c_law(k, text: str) -> tuple[int, str]:
    law, err = HcLaw(), HcError()
    code = k.hc_law_parse(text.encode(), ctypes.byref(law), ctypes.byref(err))
    return code, err.message.decode() if code else ""


def c_load(k, text: str) -> tuple[int, str]:
    table, err = ctypes.create_string_buffer(8 * 4 * limits().load_changes + 64), HcError()
    code = k.hc_load_parse(D(0.0), text.encode(), table, ctypes.byref(err))
    return code, err.message.decode() if code else ""


def py(parse, text: str) -> tuple[int, str]:
    try:
        parse(text)
    except ValueError as exc:
        return 2, str(exc)
    return 0, ""


def test_a_number_longer_than_the_buffer_is_refused_not_cut(kernel, native_host, native_fmus,
                                                            tmp_path):  # fmt: skip
    """A 70-zero number: the C kernel cut it at 63 characters (another number) and accepted
    it, Python read it whole; both refuse it now, with one message, and a 63-character number
    is read by both."""
    long = "0." + "0" * 70 + "5"
    ok = "0." + "0" * 60 + "5"  # 63 characters
    assert len(ok) == limits().token_chars
    for text in (f"0 1; 2 {long}; 4 0", f"0 1; 2 {ok}; 4 0"):
        assert c_law(kernel, text) == py(ClosureLaw.parse, text), text
    assert c_law(kernel, f"0 1; 2 {long}")[1] == (
        f"a number of the closure law is longer than {limits().token_chars} characters"
    )
    assert c_load(kernel, f"1 {long}") == py(lambda t: LoadTable.parse(0.0, t), f"1 {long}")
    p = Protocol(0.1, 0.01, strings={**LAW, "closure_law": f"0 1; 2 {long}; 4 0"})
    run = run_host(native_host, native_fmus["GovernorServo"], p, tmp_path)
    assert run.returncode == 3 and "longer than 63 characters" in run.logs[-1]


ALPHABET = st.sampled_from([*"0123456789.;, \t+-eE_xinfaINF", "\u00a0", "\u0663", "\n"])


@settings(max_examples=400, deadline=None)
@given(st.text(ALPHABET, max_size=40))
def test_law_and_load_strings_are_accepted_by_both_kinds_alike(kernel, text):
    """Random strings of digits, separators, signs and what Python's float reads besides
    (underscores, other digits, other white space, words): the kernel and the Python
    reference accept the same ones and give the same messages."""
    law, load = c_law(kernel, text), c_load(kernel, text)
    ref_law, ref_load = py(ClosureLaw.parse, text), py(lambda t: LoadTable.parse(0.0, t), text)
    assert (law[0], load[0]) == (ref_law[0], ref_load[0])
    if text.isprintable():  # Python's messages show the rest as escapes (repr)
        assert (law, load) == (ref_law, ref_load)


def test_more_points_than_the_limit_are_refused_by_both(kernel):
    n = limits().law_points
    text = "; ".join(f"{i} 0.5" for i in range(n + 1))
    assert c_law(kernel, text) == py(ClosureLaw.parse, text) == (
        2, f"closure law has more than {n} points"
    )  # fmt: skip
    text = "; ".join(f"{i} 0.1" for i in range(limits().load_changes + 1))
    assert c_load(kernel, text) == py(lambda t: LoadTable.parse(0.0, t), text) == (
        2, f"the load schedule has more than {limits().load_changes} changes"
    )  # fmt: skip


def _int(n: int) -> bytes:
    return int(n).to_bytes(4, "little", signed=True)


def _double(x: float) -> bytes:
    return bytes(D(x))


def _state_size(host, fmu, p, tmp_path) -> int:
    return reload_run(host, fmu, p, tmp_path, []).state_size
