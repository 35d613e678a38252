"""Coupling step-size study against the monolithic reference: convergence orders,
Gauss-Seidel no worse than Jacobi, and agreement at 1 ms. Short closure-law run (4 s, both
turbine region switches... the first at t = 2 s) so the test stays fast."""

from __future__ import annotations

from pathlib import Path

import pytest

from hydrocosim.unit.steps import observed_order, parse_steps, run_study

ROOT = Path(__file__).resolve().parents[1]
CLOSURE = ROOT / "scenarios" / "closure" / "fit5" / "case-1.1.toml"
LOAD = ROOT / "scenarios" / "load" / "decrease-5.toml"


def test_parse_steps_and_order_estimate():
    assert parse_steps("1,2,5ms") == [0.001, 0.002, 0.005]
    assert parse_steps("0.01s,20ms") == [0.01, 0.02]
    assert parse_steps("0.01,0.02") == [0.01, 0.02]
    with pytest.raises(ValueError):
        parse_steps("0,1ms")
    assert observed_order([0.01, 0.02, 0.04], [1e-4, 4e-4, 1.6e-3]) == pytest.approx(2.0)


@pytest.fixture(scope="module")
def closure_study(built_fmus):
    return run_study(CLOSURE, [0.001, 0.002, 0.005, 0.01], end=4.0)


def _rows(study, scheme):
    return [r for r in study[0] if r.scheme == scheme]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("scheme", "order"),
    [
        ("jacobi", 1.0),
        ("gauss-seidel", 1.0),
        ("jacobi+extrapolation", 2.0),
        ("gauss-seidel+extrapolation", 2.0),
    ],
)
def test_errors_fall_with_the_step_at_the_expected_order(closure_study, scheme, order):
    rows = _rows(closure_study, scheme)
    assert all(r.complete for r in rows)
    for key in ("speed_error_max", "head_error_max", "displacement_error_max"):
        errors = [getattr(r, key) for r in rows]
        assert errors == sorted(errors), (key, errors)  # smaller step, smaller error
    assert closure_study[1][scheme] == pytest.approx(order, abs=0.25)


@pytest.mark.slow
def test_gauss_seidel_no_worse_than_jacobi(closure_study):
    for suffix in ("", "+extrapolation"):
        jac, gs = (
            _rows(closure_study, "jacobi" + suffix),
            _rows(closure_study, "gauss-seidel" + suffix),
        )
        for rj, rg in zip(jac, gs, strict=True):
            assert rg.speed_error_max <= rj.speed_error_max
            assert rg.displacement_error_max <= rj.displacement_error_max * 1.05
            assert rg.head_error_max <= rj.head_error_max * 1.05


@pytest.mark.slow
def test_one_millisecond_agrees_with_the_monolithic_reference(closure_study):
    for r in closure_study[0]:
        if r.step == 0.001:
            assert r.speed_error_rel < 1e-3
            assert r.head_error_rel < 1e-3
            assert r.displacement_error_max < 1e-6


@pytest.mark.slow
def test_load_step_converges_too(built_fmus):
    """Deviation formulation with the PID governor: load step at 20 s, shortened to 21 s."""
    rows, orders, _ = run_study(
        LOAD, [0.002, 0.005, 0.01], ["jacobi", "jacobi+extrapolation"], end=21.0
    )
    assert orders["jacobi"] == pytest.approx(1.0, abs=0.25)
    assert orders["jacobi+extrapolation"] == pytest.approx(2.0, abs=0.3)
    assert all(r.displacement_error_max < 1e-6 for r in rows if r.step <= 0.005)
