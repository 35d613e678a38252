"""``hydrocosim turbine fit``: the paper's surface-cluster method on a characteristic table.

Round trip: on the table the paper's own Eq. 3 gives (first quadrant, per-unit,
``turbine.characteristic_table``) the fit recovers every coefficient of Eq. 2 to 1e-6
relative, with the region limits given or chosen (``auto:3``); on tables of other runners
(hypothesis) the same. The unit-quantity input, through the affinity laws, gives the per-unit
input's fit. The parameter set file it writes is accepted as a set and the report is written.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydrocosim import cli, turbine_fit
from hydrocosim.errors import EXIT_OK
from hydrocosim.fmus.physics.parameters import parameter_values, read_parameter_set_file
from hydrocosim.fmus.physics.turbine import PARAMETER_NAMES, SurfaceCluster, characteristic_table
from hydrocosim.unit.runner_table import read_runner_table
from hydrocosim.unit.turbine_fit import fit_surface_cluster, parse_regions, region_lengths

OPENINGS = np.round(np.linspace(0.05, 1.0, 20), 12)
SPEEDS = np.linspace(0.6, 1.6, 6)
HEADS = (0.8, 1.0, 1.2)
REL = 1e-6


PAPER = SurfaceCluster.paper()


def eq3_table(runner: SurfaceCluster = PAPER, openings=OPENINGS) -> pd.DataFrame:
    return characteristic_table(runner, openings, SPEEDS, HEADS)


def assert_recovered(fitted: SurfaceCluster, runner: SurfaceCluster, rel: float = REL) -> None:
    for name in PARAMETER_NAMES:
        got, want = getattr(fitted, name), getattr(runner, name)
        assert got == pytest.approx(want, rel=rel), name


def test_the_table_is_the_papers_eq3_in_its_first_quadrant():
    """At full opening and rated head the table is Eq. 28 as printed: M = 1 - 0.08 (X^2 - 1)
    - 0.3 (X - 1), Q = 1.65 - 0.5 - 0.15 X; below the limits the torque is continuous."""
    t = eq3_table()
    full = t[(t["opening"] == 1.0) & (t["head"] == 1.0)]
    X = full["speed"].to_numpy()
    np.testing.assert_allclose(full["torque"], 1 - 0.08 * (X * X - 1) - 0.3 * (X - 1), rtol=1e-14)
    np.testing.assert_allclose(full["flow"], 1.65 - 0.5 - 0.15 * X, rtol=1e-14)
    rated = t[(t["opening"] == 1.0) & (t["speed"] == 1.0) & (t["head"] == 1.0)]
    np.testing.assert_allclose(rated[["flow", "torque"]].to_numpy(), [[1.0, 1.0]], atol=1e-15)
    fine = characteristic_table(SurfaceCluster.paper(), np.linspace(0.55, 0.9, 3501), [1.3])
    assert np.abs(np.diff(fine["torque"])).max() < 1e-3  # no jump at 0.6 or 0.85


@pytest.mark.parametrize("regions", [(0.6, 0.85), "auto:3"])
def test_round_trip_recovers_every_paper_coefficient(regions):
    fit = fit_surface_cluster(eq3_table(), regions)
    assert_recovered(fit.runner, SurfaceCluster.paper())
    assert fit.regions_chosen == (regions == "auto:3")
    assert fit.torque_rms < 1e-12 and fit.flow_rms < 1e-12
    assert [s.rows for s in fit.region_summaries()] == [11 * 18, 5 * 18, 4 * 18]


def test_auto_regions_find_limits_between_the_tables_openings():
    """Openings 0.07, 0.136, ... (no row at 0.6 or 0.85): the limits are where the region
    surfaces meet, found to 1e-6 all the same."""
    fit = fit_surface_cluster(eq3_table(openings=np.linspace(0.07, 1.0, 15)), "auto:3")
    assert fit.runner.region_limits == pytest.approx((0.6, 0.85), rel=REL)
    assert_recovered(fit.runner, SurfaceCluster.paper())


def _runner(draw_values: dict[str, float]) -> SurfaceCluster:
    v = dict(draw_values)
    v["e_qy0"] = 1.0 - v["e_qx"] - 0.5 * v["e_qy1"]  # a steady per-unit rated point
    return SurfaceCluster(**v)


RUNNERS = st.fixed_dictionaries(
    {
        "e_x1": st.floats(-0.4, -0.05),
        "e_x0": st.floats(-0.6, -0.1),
        "e_h1": st.floats(0.8, 2.5),
        "c_y1": st.floats(1.4, 2.5),
        "c_y2": st.floats(0.8, 1.3),
        "c_y3": st.floats(0.1, 0.7),
        "c_yx": st.floats(0.2, 1.0),
        "y_b1": st.floats(0.25, 0.55),
        "y_b2": st.floats(0.7, 0.9),
        "e_qx": st.floats(-0.4, -0.05),
        "e_qy1": st.floats(-1.5, -0.3),
        "e_qh0": st.floats(0.1, 0.4),
        "e_qh1": st.floats(0.1, 0.8),
    }
).map(_runner)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(RUNNERS)
def test_round_trip_on_other_runners(runner):
    fit = fit_surface_cluster(eq3_table(runner), runner.region_limits)
    assert_recovered(fit.runner, runner)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(RUNNERS)
def test_auto_regions_on_other_runners(runner):
    fit = fit_surface_cluster(eq3_table(runner), "auto:3")
    assert_recovered(fit.runner, runner)


def test_region_lengths_are_the_integral_of_c_along_b_c():
    """L_k(Y) of the fit, weighted by c, is the integral of c(y) from 1 to Y that the offsets D
    give (turbine.steady_characteristic at the speed where 1 - c_yx X = 1)."""
    paper = SurfaceCluster.paper()
    Y = np.linspace(0.0, 1.2, 121)
    integral = region_lengths(Y, paper.region_limits) @ np.array(paper.region_coefficients)
    exact = [
        -paper.c_y3 * 0.15 - paper.c_y2 * 0.25 - paper.c_y1 * (0.6 - y)
        if y < 0.6
        else -paper.c_y3 * 0.15 - paper.c_y2 * (0.85 - y)
        if y < 0.85
        else paper.c_y3 * (y - 1.0)
        for y in Y
    ]
    np.testing.assert_allclose(integral, exact, atol=1e-15)


def test_parse_regions():
    assert parse_regions("0.6,0.85") == (0.6, 0.85)
    assert parse_regions("auto") == parse_regions("auto:3") == "auto:3"
    for bad in ("auto:4", "0.9,0.6", "0.6", "a,b", "0.6,1.0"):
        with pytest.raises(ValueError):
            parse_regions(bad)


# -- unit quantities --------------------------------------------------------------------------

RATED = {"D": 2.5, "n_r": 300.0, "H_r": 100.0}
Q_R, M_R = 48.0, 4.2e5  # the runner's rated flow [m^3/s] and torque [N m]


def test_the_unit_quantity_path_agrees_with_the_per_unit_path(tmp_path):
    """A unit table (n11, Q11, M11 at one head, rated point from its own rows at opening 1)
    against the per-unit table the affinity laws give at the heads 0.8, 1, 1.2: the same fit."""
    other = SurfaceCluster(**{**SurfaceCluster.paper().as_dict(), "c_y2": 1.1, "y_b1": 0.55})
    base = characteristic_table(other, OPENINGS, SPEEDS, (1.0,))
    D, n_r, H_r = RATED["D"], RATED["n_r"], RATED["H_r"]
    n11_r = n_r * D / math.sqrt(H_r)
    unit = pd.DataFrame(
        {
            "opening": base["opening"],
            "n11": base["speed"] * n11_r,
            "Q11": base["flow"] * Q_R / (D * D * math.sqrt(H_r)),
            "M11": base["torque"] * M_R / (D**3 * H_r),
        }
    )
    unit.to_csv(tmp_path / "runner.csv", index=False)
    (tmp_path / "runner.toml").write_text(
        "D = 2.5\nn_r = 300.0\nH_r = 100.0\nheads = [0.8, 1.0, 1.2]\n"
    )
    rows = []
    for h in HEADS:  # n = n11 sqrt(H)/D, Q = Q11 D^2 sqrt(H), M = M11 D^3 H, per unit of rated
        H = h * H_r
        rows.append(
            pd.DataFrame(
                {
                    "opening": unit["opening"],
                    "speed": unit["n11"] * math.sqrt(H) / D / n_r,
                    "head": h,
                    "flow": unit["Q11"] * D * D * math.sqrt(H) / Q_R,
                    "torque": unit["M11"] * D**3 * H / M_R,
                }
            )
        )
    per_unit = pd.concat(rows).sort_values("opening", kind="stable")
    per_unit.to_csv(tmp_path / "per-unit.csv", index=False)
    converted = read_runner_table(tmp_path / "runner.csv")
    assert converted.kind == "unit"
    columns = ["opening", "speed", "head", "flow", "torque"]
    order = ["opening", "speed", "head"]
    mine = converted.frame[columns].sort_values(order, ignore_index=True)
    theirs = per_unit[columns].sort_values(order, ignore_index=True)
    np.testing.assert_allclose(mine.to_numpy(), theirs.to_numpy(), rtol=1e-12, atol=1e-12)
    # the affinity laws are not a surface cluster: the fit is least squares, the same for both
    a = turbine_fit(tmp_path / "runner.csv", regions=(0.55, 0.85)).fit
    b = turbine_fit(tmp_path / "per-unit.csv", regions=(0.55, 0.85)).fit
    assert (a.kind, b.kind) == ("unit", "per-unit")
    assert a.torque_rms == pytest.approx(b.torque_rms, rel=1e-9)
    assert_recovered(a.runner, b.runner)
    # the rated flow and torque given instead of interpolated: the same again
    (tmp_path / "given.toml").write_text(
        f"D = 2.5\nn_r = 300.0\nH_r = 100.0\nQ_r = {Q_R}\nM_r = {M_R}\nheads = [0.8, 1.0, 1.2]\n"
    )
    given = read_runner_table(tmp_path / "runner.csv", tmp_path / "given.toml").frame
    np.testing.assert_allclose(given[columns].to_numpy(), converted.frame[columns].to_numpy(),
                               rtol=1e-12)  # fmt: skip


# -- the command line and the files ----------------------------------------------------------


def test_the_command_line_writes_a_parameter_set_and_a_report(tmp_path, capsys):
    eq3_table().to_csv(tmp_path / "eq3.csv", index=False)
    out = tmp_path / "paper-runner.toml"
    code = cli.main(["turbine", "fit", str(tmp_path / "eq3.csv"), "-o", str(out), "--base", "fit5"])
    assert code == EXIT_OK
    text = capsys.readouterr().out
    assert "region limits 0.6, 0.85 chosen" in text and str(out) in text
    file = read_parameter_set_file(out)
    assert file.base == "fit5"
    assert_recovered(SurfaceCluster.from_mapping(file.values), SurfaceCluster.paper())
    values = parameter_values(str(out))
    assert values["T_w"] == 2.0 and values["c_y1"] == pytest.approx(1.548, rel=REL)
    report = tmp_path / "paper-runner-fit"
    names = {p.name for p in report.iterdir()}
    assert names == {"report.md", "fit.json", "residuals.csv", "torque.png", "flow.png",
                     "residuals.png"}  # fmt: skip
    summary = json.loads((report / "fit.json").read_text())
    assert summary["regions"] == "auto:3" and len(summary["by_region"]) == 3
    assert summary["by_region"][2]["openings"] == [0.85, None]
    residuals = pd.read_csv(report / "residuals.csv")
    assert len(residuals) == 360 and residuals["torque_residual"].abs().max() < 1e-12
    assert "| `c_y1` | 1.548 |" in (report / "report.md").read_text()
    # --report elsewhere, no plots
    args = ["-o", str(tmp_path / "b.toml"), "--regions", "0.6,0.85", "--report",
            str(tmp_path / "r"), "--no-plots"]  # fmt: skip
    assert cli.main(["turbine", "fit", str(tmp_path / "eq3.csv"), *args]) == EXIT_OK
    assert {p.suffix for p in (tmp_path / "r").iterdir()} == {".md", ".json", ".csv"}
