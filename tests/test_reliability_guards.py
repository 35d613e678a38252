"""Guards before a run: in-range values that cost hours (``substep = 1e-8``, 10000 MOC reaches of
a 1-m penstock, ``omega_r = 1e-3``) and communication steps the coupling does not resolve
(``--step 0.5`` with the PID governor: NaN in steady operation; ``--step 10``: a 29-m rotor
eccentricity "complete") are refused before anything starts, naming what decides, with the
largest safe step; ``--force`` runs them anyway. No bundled scenario is refused."""

from __future__ import annotations

from pathlib import Path

import pytest

from hydrocosim import cli
from hydrocosim.errors import ScenarioError
from hydrocosim.unit import guards
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.scenario import load_scenario
from hydrocosim.unit.suite import discover

ROOT = Path(__file__).resolve().parents[1]
S = ROOT / "scenarios"
STEADY = S / "load" / "steady.toml"
DECREASE = S / "load" / "decrease-5.toml"
CLOSURE = S / "closure" / "fit5" / "case-1.1.toml"


@pytest.mark.parametrize(
    "scenario, step, limit, suggestion",
    [
        (STEADY, "0.5", "0.05 s (2.5 servo time constants T_y", "0.05"),
        (STEADY, "10", "0.05 s (2.5 servo time constants T_y", "0.05"),
        (CLOSURE, "10", "0.314 s (the shaft's rotation period 2 pi/omega_r", "0.25"),
    ],
)
def test_a_step_the_coupling_does_not_resolve_is_refused(
    scenario, step, limit, suggestion, tmp_path, capsys
):
    out = tmp_path / "o"
    assert cli.main(["run", str(scenario), "--step", step, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hydrocosim: error: command line: --step: expected a communication ")
    assert f"at most {limit}" in err and f"use --step {suggestion}, or --force" in err, err
    assert err.count("\n") == 1 and not out.exists()


def test_the_safe_step_is_stable_and_twice_it_is_not(native_fmus):
    """The limit with the PID governor, where it was measured: a 5 % load decrease (table1,
    T_y = 0.02 s, k_d = 3 s) runs at the suggested 0.05 s like at 0.01 s; at 0.1 s the
    coupled loop blows up (NaN), which --force shows."""
    base = {"fmus.kind": "native", "scenario.end_time": 40.0}
    ref = run_scenario(DECREASE, base, write=False)
    safe = run_scenario(DECREASE, {**base, "coupling.step": 0.05}, write=False)
    assert ref.complete and safe.complete
    assert safe.summary["speed_max"] == pytest.approx(ref.summary["speed_max"], rel=1e-3)
    with pytest.raises(ScenarioError, match=r"coupling\.step: expected a communication step"):
        run_scenario(DECREASE, {**base, "coupling.step": 0.1}, write=False)
    forced = run_scenario(DECREASE, {**base, "coupling.step": 0.1}, write=False, force=True)
    assert not forced.complete and "nan" in forced.error


@pytest.mark.parametrize(
    "scenario, sets, option, what",
    [
        (CLOSURE, ["substep=1e-8"], "--set substep", "RK4 substeps (substep 1e-08 s"),
        (CLOSURE, ["omega_r=1e-3"], "--set omega_r", "substeps of orbit shooting before t = 0"),
        (
            S / "elastic" / "load" / "increase-10.toml",
            ["L_p=1", "N_p=10000", "a_p=1500"],
            "--set N_p",
            "MOC node updates (N_p = 10000 reaches",
        ),
    ],
)
def test_a_run_that_would_cost_hours_is_refused(scenario, sets, option, what, tmp_path, capsys):
    args = ["run", str(scenario), "--out", str(tmp_path / "o")]
    for item in sets:
        args += ["--set", item]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hydrocosim: error: command line: {option}: expected a run of at ")
    assert "of computing, this one needs at least " in err and what in err, err
    assert "use --force to run it anyway" in err and not (tmp_path / "o").exists()


def test_no_bundled_scenario_is_refused():
    paths = discover(S)
    assert len(paths) > 40
    for path in paths:
        scenario = load_scenario(path)
        guards.check_run(scenario, str(path))
        assert guards.estimated_cost(scenario).total < guards.COST_BOUND_S / 10, path


def test_the_suggested_step_divides_the_run():
    assert guards.divisor_step(30.0, 0.314) == 0.25
    assert guards.divisor_step(60.0, 0.05) == 0.05
    assert guards.divisor_step(1.2, 0.5) == 0.2
    assert guards.divisor_step(7.0, 3.0) == 1.0
