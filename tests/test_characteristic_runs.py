"""Runs with the characteristic turbine (native FMUs on the Francis table of fit5): a malformed
table is refused before any FMU is built or started; with the vanes held open after a full load
rejection the unit settles at the characteristic's runaway speed; with the vanes closed it
coasts down by e_n and the characteristic's zero-opening torque to the end time; the
co-simulation of the closure laws agrees with the monolithic reference on the same table."""

from __future__ import annotations

import math

import numpy as np
import pytest
from characteristic_support import FRANCIS_TABLE, data_line, replace_field, table_lines
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hydrocosim import cli
from hydrocosim.fmus.physics import characteristic as ch
from hydrocosim.fmus.physics import suter_file
from hydrocosim.fmus.physics.parameters import parameter_values
from hydrocosim.unit import characteristic as unit_characteristic
from hydrocosim.unit import fmu_sets
from hydrocosim.unit.monolithic import output_times, reference_solution
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.scenario import Scenario, load_scenario

ROOT = FRANCIS_TABLE.parents[1]
CLOSURES = sorted((ROOT / "turbine" / "characteristic" / "closure").glob("case-*.toml"))
NATIVE = {"fmus.kind": "native"}


@pytest.fixture(scope="module")
def table():
    return suter_file.read_table(FRANCIS_TABLE)


def characteristic_law(law, end_time, **sections) -> Scenario:
    """A load rejection with the prescribed opening ``law`` and the characteristic turbine."""
    return Scenario.closure_law(
        law,
        end_time=end_time,
        fmus={"kind": "native", "turbine": "characteristic"},
        turbine={"characteristic": str(FRANCIS_TABLE)},
        **sections,
    )


def test_a_malformed_table_exits_2_before_any_fmu(tmp_path, capsys, monkeypatch):
    lines = table_lines()
    bad = tmp_path / "bad.csv"
    i = data_line(lines, 1, 7)
    bad.write_text("\n".join(replace_field(lines, i, 2, "nan")) + "\n")
    scenario = tmp_path / "case.toml"
    source = (ROOT / "turbine" / "characteristic" / "closure" / "case-1.1.toml").read_text()
    scenario.write_text(source.replace("../../francis-fit5.csv", "bad.csv"))

    def no_build(*args, **kwargs):
        raise AssertionError("an FMU was built for a malformed table")

    monkeypatch.setattr(unit_characteristic, "characteristic_fmus", no_build)
    monkeypatch.setattr(fmu_sets, "characteristic_fmus", no_build)
    monkeypatch.setattr(fmu_sets, "built_fmus", no_build)
    out = tmp_path / "out"
    assert cli.main(["run", str(scenario), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{bad}: row {i} (line {i + 1}), column WH: expected a finite number, got nan" in err
    assert not out.exists()
    # no table file, and a table without the characteristic turbine
    scenario.write_text(source.replace("../../francis-fit5.csv", "none.csv"))
    assert cli.main(["run", str(scenario), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "turbine.characteristic: expected a characteristic table (CSV)" in err
    assert "does not exist" in err
    scenario.write_text(source.replace('turbine = "characteristic"\n', ""))
    assert cli.main(["run", str(scenario), "--no-progress"]) == 2
    assert 'turbine.characteristic: only used with fmus.turbine = "characteristic"' in (
        capsys.readouterr().err
    )


def steady_flow(table, n: float, y: float) -> float:
    return brentq(lambda q: ch.characteristic_head(table, q, n, y) - 1.0, -0.5, 3.0)


def test_vanes_held_open_settle_at_the_runaway_speed(table):
    """Governor off after a full load rejection at full opening: the speed settles where the
    characteristic's torque at rated head vanishes (within 0.5 %)."""
    runaway = brentq(
        lambda n: ch.characteristic_torque(table, steady_flow(table, n, 1.0), n, 1.0), 1.0, 3.0
    )
    out = run_scenario(
        characteristic_law(
            [(0.0, 1.0), (40.0, 1.0)],
            40.0,
            coupling={"step": 0.02, "scheme": "gauss-seidel", "extrapolation": "linear"},
        ),
        write=False,
        plots=False,
    )
    assert out.complete
    frame = out.frame
    speed = frame["Shafting.speed"].to_numpy()
    assert speed[-1] == pytest.approx(runaway, rel=5e-3)
    assert np.ptp(speed[-250:]) < 1e-3 * runaway  # settled
    assert frame["PenstockTurbine.head"].iloc[-1] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("e_n", [0.0, 0.5])
def test_closed_vanes_coast_down_to_the_end_time(table, e_n):
    """The vanes closed in 10 s: no flow, the inlet head, the zero-opening torque, and the
    speed of T_ab dX/dt = m_0(X) - e_n (X - 1) to the end time (no standstill stop)."""
    scenario = characteristic_law([(0.0, 1.0), (10.0, 0.0)], 30.0, parameters={"e_n": e_n})
    out = run_scenario(scenario, write=False, plots=False)
    assert out.complete and out.result.end_reason is None
    frame = out.frame
    t = frame["time"].to_numpy()
    assert t[-1] == pytest.approx(30.0)
    after = t >= 10.1
    speed = frame["Shafting.speed"].to_numpy()
    assert np.all(frame["PenstockTurbine.flow"].to_numpy()[after] == 0.0)
    assert np.all(frame["PenstockTurbine.head"].to_numpy()[after] == 1.0)
    torque = frame["PenstockTurbine.torque"].to_numpy()
    m0 = np.array([ch.zero_flow_torque(table, n) for n in speed[after]])
    np.testing.assert_allclose(torque[after], m0, rtol=1e-12)
    T_ab = parameter_values("fit5")["T_ab"]
    k = -ch.zero_flow_torque(table, 1.0)  # disc friction: m_0(n) = -k n^2
    solution = solve_ivp(
        lambda _t, x: [(-k * x[0] * abs(x[0]) - e_n * (x[0] - 1.0)) / T_ab],
        (10.1, 30.0),
        [speed[after][0]],
        t_eval=t[after],
        rtol=1e-10,
        atol=1e-12,
    )
    np.testing.assert_allclose(speed[after], solution.y[0], rtol=2e-4)
    if e_n == 0.0:  # X(t) = X_c/(1 + k X_c (t - t_c)/T_ab): never at rest
        x_c = speed[after][0]
        analytic = x_c / (1.0 + k * x_c * (t[after] - 10.1) / T_ab)
        np.testing.assert_allclose(speed[after], analytic, rtol=2e-4)
    assert np.all(np.isfinite(frame.to_numpy()))


def rises_until_closure(frame, stop: float) -> tuple[float, float]:
    t = frame["time"]
    window = frame[t <= stop + 1e-9]
    return window["Shafting.speed"].max() - 1.0, window["PenstockTurbine.head"].max() - 1.0


def check_against_the_monolithic(path) -> None:
    scenario = load_scenario(path, NATIVE)
    out = run_scenario(path, NATIVE, write=False, plots=False)
    assert out.complete
    stop = scenario.governor.closure_law().closing_time()
    speed, head = rises_until_closure(out.frame, stop)
    solution = reference_solution(scenario, path)
    ref = solution.outputs(output_times(scenario))
    import pandas as pd

    ref_speed, ref_head = rises_until_closure(pd.DataFrame(ref), stop)
    assert speed == pytest.approx(ref_speed, rel=2e-3), path.name
    assert head == pytest.approx(ref_head, rel=2e-3), path.name


def test_closure_case_matches_the_monolithic_reference():
    """Case 2.1 (its head maximum at full closure): co-simulation and monolithic reference on
    the same table agree within 0.2 % of the speed and head rise up to T_close."""
    check_against_the_monolithic(next(p for p in CLOSURES if p.name == "case-2.1.toml"))


@pytest.mark.slow
@pytest.mark.parametrize("path", CLOSURES, ids=[p.stem for p in CLOSURES])
def test_every_closure_case_matches_the_monolithic_reference(path):
    check_against_the_monolithic(path)


def test_the_shipped_scenarios_are_what_their_script_writes(tmp_path, monkeypatch):
    import runpy

    script = runpy.run_path(str(ROOT.parent / "tools" / "turbine_scenarios.py"))
    for kind, folder in script["SOURCES"].items():
        for source in sorted(folder.glob("*.toml")):
            shipped = ROOT / "turbine" / "characteristic" / kind / source.name
            assert shipped.read_text() == script["characteristic"](source.read_text(), kind)
            assert load_scenario(shipped).stops_at_standstill is False
            fit = ROOT / "turbine" / "fit" / kind / source.name
            assert fit.read_text() == script["fit"](source.read_text(), kind)
            paper = load_scenario(source)
            fitted = load_scenario(fit)  # the surface cluster: the paper's standstill stop
            assert fitted.stops_at_standstill is paper.stops_at_standstill
            assert fitted.runner() != paper.runner()
            assert fitted.governor == paper.governor and fitted.load == paper.load
    assert math.isclose(len(CLOSURES), 11)
