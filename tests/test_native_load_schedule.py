"""The native LoadSchedule (fmus/native/c/hc_load.c, load_schedule.c): the kernel's table of
the FMU's arrays gives ``LoadTable``'s value at every time, bit for bit (steps, ramps, changes
at one time, the tolerance at a change time, a drifting clock) and refuses what ``LoadTable``
refuses with its message; the FMU in the C host (empty environment) outputs the table on the
grid, FMI 2.0 and 3.0, the same as the pythonfmu LoadSchedule run by fmpy; changes that make
no table are an error leaving initialisation mode, the host alive."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from native_support import HcError, Protocol, compile_kernel, run_fmpy, run_host

from hydrocosim.fmus.physics.load_schedule import LoadChange, LoadTable
from hydrocosim.fmus.tables import LOAD_CHANGES

D = ctypes.c_double

TABLES = [
    (0.0, []),
    (0.01, [(1, -0.05)]),
    (0.0, [(1.0, -0.05, 0.0), (2, 0.02, 0.5), (3, 0.1)]),
    (0.2, [(0.5, 0.1), (0.5, 0.3), (0.5, 0.2, 1.5), (2.0, -0.1, 0), (2.0, 0.4, 0.25)]),
    (-0.3, [(1e-3, 0.7, 2), (2.001, 0), (30, 1.25, 100)]),
    (1.0, [(20, 0)]),
]
"""(initial, changes (time, value[, ramp])): changes at one time, ramps, a negative start."""
BAD = [
    (0.0, [(2, 0.1, 1), (2.5, 0.0)]),  # before the ramp has ended
    (0.0, [(1, math.nan)]),
    (0.0, [(math.inf, 0.1)]),
    (0.0, [(1, 0.1, -1)]),
    (0.0, [(1, 0.1), (0.5, 0.2)]),
]


def load_table(initial: float, changes) -> LoadTable:
    return LoadTable(initial, tuple(LoadChange(*map(float, c)) for c in changes))


@pytest.fixture(scope="module")
def k(tmp_path_factory):
    lib = compile_kernel(tmp_path_factory.mktemp("kernel"))
    lib.hc_load_value.restype = D
    return lib


def c_table(k, initial: float, changes):
    """(code, message, table buffer) of hc_load_from_arrays."""
    table, err = ctypes.create_string_buffer(8 * 4 * LOAD_CHANGES + 64), HcError()
    columns = [[float(c[i]) if i < len(c) else 0.0 for c in changes] for i in range(3)]
    arrays = [(D * max(1, len(changes)))(*column) for column in columns]
    code = k.hc_load_from_arrays(D(initial), *arrays, len(changes), table, ctypes.byref(err))
    return code, err.message.decode(), table


def times_around(table: LoadTable) -> list[float]:
    """Times on a 10-ms grid, a drifting clock (t += dt) and around every break point: exactly
    at it, a tolerance away, the neighbouring doubles."""
    out = [i * 0.01 for i in range(-100, 3200)]
    t = 0.0
    for _ in range(3200):
        t += 0.01  # 19.999999999999996 at "20"
        out.append(t)
    for b in table.breakpoints():
        for d in (0.0, 1e-9, 2e-9, 1e-10, 5e-10, 1e-6):
            out += [b - d * max(1.0, abs(b)), b + d * max(1.0, abs(b))]
        out += [float(np.nextafter(b, -math.inf)), float(np.nextafter(b, math.inf))]
    return out


@pytest.mark.parametrize(("initial", "changes"), TABLES)
def test_value_is_load_table_value_bit_for_bit(k, initial, changes):
    table = load_table(initial, changes)
    code, _, c = c_table(k, initial, changes)
    assert code == 0
    times = times_around(table)
    got = [k.hc_load_value(c, D(t)) for t in times]
    assert got == [table.value(t) for t in times]
    assert len(set(got)) > len(table.changes)  # the values change (and ramp)


@pytest.mark.parametrize(("initial", "changes"), BAD)
def test_refused_schedules_have_the_python_messages(k, initial, changes):
    with pytest.raises(ValueError) as info:
        load_table(initial, changes)
    code, message, _ = c_table(k, initial, changes)
    assert (code, message) == (2, str(info.value))


def test_more_changes_than_the_table_holds_are_refused(k):
    changes = [(i, i * 1e-3) for i in range(LOAD_CHANGES + 1)]
    code, message, _ = c_table(k, 0.0, changes)
    assert (code, message) == (2, f"the load schedule has more than {LOAD_CHANGES} changes")
    assert c_table(k, 0.0, changes[:-1])[0] == 0


# -- the FMU ----------------------------------------------------------------------------------

SCHEDULE = [(1.0, -0.05, 0.0), (1.5, 0.02, 0.5), (2.5, 0.1, 0.0), (2.5, 0.15, 0.0)]


def schedule_protocol(stop: float, initial: float, changes, **kw) -> Protocol:
    """The host's protocol setting the LoadSchedule's ``initial`` and arrays."""
    return Protocol(
        stop,
        0.01,
        reals={"initial": initial},
        integers={"change_count": len(changes)},
        arrays={
            name: [c[i] for c in changes]
            for i, name in enumerate(("change_time", "change_value", "change_ramp"))
        },
        **kw,
    )


@pytest.fixture(scope="module")
def python_schedule(tmp_path_factory):
    from hydrocosim.fmus.build import build_load_schedule

    return build_load_schedule(tmp_path_factory.mktemp("load-schedule"))


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmu_outputs_the_table_on_the_grid(native_host, native_fmus, native_fmus3, fmi, tmp_path):
    fmus = native_fmus if fmi == 2 else native_fmus3
    p = schedule_protocol(3.0, 0.01, SCHEDULE, outputs=["load_torque"])
    run = run_host(native_host, fmus["LoadSchedule"], p, tmp_path)
    assert run.returncode == 0 and run.fails == [] and run.logs == []
    table = load_table(0.01, SCHEDULE)
    # the host's time is k * step; the FMU's the end of the last step, t + h
    times = [0.0] + [(i - 1) * 0.01 + 0.01 for i in range(1, 301)]
    assert run.rows[:, 1].tolist() == [table.value(t) for t in times]
    assert run.rows[100, 1] == -0.05 and run.rows[99, 1] == 0.01 and run.rows[-1, 1] == 0.15


def test_fmu_equals_the_pythonfmu_load_schedule(
    native_host, native_fmus, python_schedule, tmp_path
):
    p = schedule_protocol(3.0, 0.01, SCHEDULE, outputs=["load_torque"])
    run = run_host(native_host, native_fmus["LoadSchedule"], p, tmp_path)
    ref = run_fmpy(python_schedule, p)
    assert ref.failure is None and np.array_equal(run.rows, ref.rows)


@pytest.mark.parametrize("fmi", [2, 3])
def test_malformed_schedule_fails_leaving_initialisation(
    native_host, native_fmus, native_fmus3, fmi, tmp_path
):
    """As the pythonfmu shell, which builds the table on first use: entering initialisation
    mode is fine, leaving it is an error with LoadTable's message; the host frees the
    instance."""
    fmus = native_fmus if fmi == 2 else native_fmus3
    p = schedule_protocol(0.1, 0.0, [(1, 0.1, 0.0), (0.5, 0.2, 0.0)])
    run = run_host(native_host, fmus["LoadSchedule"], p, tmp_path)
    assert run.returncode == 3 and run.fails == [f"fmi{fmi}ExitInitializationMode 3"]
    assert run.logs == [
        "3 logStatusError: LoadSchedule: load change at t = 0.5 s starts before the previous "
        "one has ended (t = 1.0 s)"
    ]
