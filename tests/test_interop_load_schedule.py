"""The LoadSchedule FMU's table (fmus/physics/load_schedule.py) gives the master manipulator's
values on the communication grid, also with a drifting clock, and round-trips its text form."""

from __future__ import annotations

import pytest
from fmpy import simulate_fmu

from hydrocosim.fmus.physics.load_schedule import LoadChange, LoadTable
from hydrocosim.fmus.tables import load_table_parameters
from hydrocosim.unit.loads import LoadChange as MasterChange
from hydrocosim.unit.loads import LoadSchedule

CHANGES = [(1.0, -0.05, 0.0), (2.0, 0.02, 0.5), (3.0, 0.1, 0.0)]


def test_table_matches_the_manipulator_on_the_grid():
    table = LoadTable(0.01, tuple(LoadChange(*c) for c in CHANGES))
    master = LoadSchedule(0.01, [MasterChange(*c) for c in CHANGES])
    for k in range(401):
        t = k * 0.01
        assert table.value(t) == master.value(t), t


def test_table_takes_a_change_at_a_drifting_clock_and_round_trips():
    table = LoadTable.parse(0.0, "20 -0.05")
    t = 0.0
    for _ in range(2000):
        t += 0.01  # 19.999999999999... as in tools that accumulate the time
    assert t != 20.0 and table.value(t) == -0.05
    assert LoadTable.parse(table.initial, table.to_text()) == table
    with pytest.raises(ValueError, match="starts before"):
        LoadTable.parse(0.0, "2 0.1 1; 2.5 0.0")


def test_load_schedule_fmu(tmp_path):
    from hydrocosim.fmus.build import build_load_schedule

    fmu = build_load_schedule(tmp_path)
    result = simulate_fmu(
        str(fmu),
        stop_time=2.0,
        output_interval=0.01,
        start_values=load_table_parameters(LoadTable(0.0, (LoadChange(1.0, -0.05),))),
        output=["load_torque"],
    )
    values = dict(zip((round(t, 6) for t in result["time"]), result["load_torque"], strict=True))
    assert values[0.99] == 0.0 and values[1.0] == -0.05 and values[2.0] == -0.05
