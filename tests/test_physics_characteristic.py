"""The characteristic turbine (fmus/physics/suter.py, suter_file.py, characteristic.py,
characteristic_blocks.py): the shipped table is what its script writes and reproduces the
Francis runner it tabulates; the interpolation is C1, periodic, agrees with scipy's PCHIP and is
exact for a head quadratic in 1/Y; a malformed table is refused naming its row and column; the
rigid column's implicit step and the turbine node solve their equations; the blocks are steady
at rated and closed vanes stop the flow."""

from __future__ import annotations

import math
import runpy

import numpy as np
import pytest
from characteristic_support import (
    COARSE_GRID,
    FRANCIS_TABLE,
    ROOT,
    data_line,
    replace_field,
    runner_function,
    small_table,
    table_lines,
)
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from hydrocosim.fmus.physics import characteristic as ch
from hydrocosim.fmus.physics import francis, suter, suter_file
from hydrocosim.fmus.physics.characteristic_blocks import CharacteristicPenstockTurbineModel
from hydrocosim.fmus.physics.errors import ModelRangeError
from hydrocosim.fmus.physics.suter_file import CharacteristicTableError


@pytest.fixture(scope="module")
def table() -> suter.SuterTable:
    return suter_file.read_table(FRANCIS_TABLE)


def test_shipped_table_is_what_its_script_writes(tmp_path, table):
    script = runpy.run_path(str(ROOT / "tools" / "francis_table.py"))
    out = tmp_path / "francis.csv"
    assert script["main"]([str(out)]) == 0
    again = suter_file.read_table(out)
    assert again.openings == table.openings == francis.FIT5_OPENINGS
    np.testing.assert_allclose(again.x, table.x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(again.WH, table.WH, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(again.WB, table.WB, rtol=1e-12, atol=1e-15)
    comments = [line for line in FRANCIS_TABLE.read_text().splitlines() if line.startswith("#")]
    assert comments == [line for line in out.read_text().splitlines() if line.startswith("#")]


def test_table_reproduces_the_runner(table):
    hm = runner_function()
    rng = np.random.default_rng(3)
    for q, n, y in rng.uniform([-1.5, -1.5, 0.02], [1.5, 2.5, 1.2], size=(500, 3)):
        h, m = hm(q, n, y)
        scale = 1.0 + q * q + n * n
        assert ch.characteristic_head(table, q, n, y) == pytest.approx(h, abs=3e-3 * scale)
        assert ch.characteristic_torque(table, q, n, y) == pytest.approx(m, abs=2e-3 * scale)
    # at rated head, where the unit runs, to 2e-4
    for y in (0.05, 0.2, 0.55, 0.85, 1.0, 1.15):
        for n in (0.3, 1.0, 1.7):
            q = brentq(lambda q, n=n, y=y: hm(q, n, y)[0] - 1.0, -3.0, 3.0)
            assert ch.characteristic_head(table, q, n, y) == pytest.approx(1.0, abs=2e-4)
            assert ch.characteristic_torque(table, q, n, y) == pytest.approx(
                hm(q, n, y)[1], abs=2e-4
            )
    # the rated point exactly: x = 5 pi/4 is on the grid, opening 1 a row
    assert 2 * np.array(table.values(suter.RATED_X, 1.0)[:2]) == pytest.approx(
        [1.0, 1.0], abs=1e-15
    )


def test_interpolation_is_c1_and_periodic(table):
    eps = 1e-7
    for y in (0.03, 0.1, 0.45, 1.0, 1.3):
        for i in range(0, len(table.x), 17):
            x = table.x[i]
            below = table.values(max(x - eps, 0.0), y)
            above = table.values(min(x + eps, 2 * math.pi), y)
            assert below[0] == pytest.approx(above[0], abs=1e-5 * (1 + abs(below[0])))
            assert below[2] == pytest.approx(above[2], abs=1e-4 * (1 + abs(below[2])))
            # dWH/dx is the derivative of WH
            mid = table.values(x + 0.3 * (table.x[min(i + 1, len(table.x) - 1)] - x), y)
            fd = (
                table.values(x + 0.3 * (table.x[min(i + 1, len(table.x) - 1)] - x) + eps, y)[0]
                - mid[0]
            ) / eps
            assert fd == pytest.approx(mid[2], abs=1e-4 * (1 + abs(mid[2])))
    for x in (0.3, 2.0, 3.9, 5.5):
        for y in table.openings[1:-1]:
            a, b = table.values(x, y - eps), table.values(x, y + eps)
            da = (np.array(table.values(x, y - eps)) - np.array(table.values(x, y - 2 * eps))) / eps
            db = (np.array(table.values(x, y + 2 * eps)) - np.array(b)) / eps
            assert np.all(np.abs(np.array(a) - np.array(b)) <= 4 * eps * np.abs(da) + 1e-9)
            np.testing.assert_allclose(da, db, rtol=1e-3, atol=1e-3)
    assert table.values(0.0, 0.5) == pytest.approx(table.values(2 * math.pi, 0.5), abs=1e-13)


def test_pchip_slopes_are_scipys():
    rng = np.random.default_rng(4)
    x = np.concatenate([[0.0], np.sort(rng.uniform(0.1, 2 * math.pi - 0.1, 40)), [2 * math.pi]])
    f = np.sin(x) + 0.3 * np.cos(3 * x) + 0.1 * rng.standard_normal(len(x))
    f[-1] = f[0]
    ours = suter.periodic_pchip_slopes(list(x), list(f))
    # the periodic slopes are scipy's at the nodes of the data extended over the seam
    ext_x = np.concatenate([[x[-2] - 2 * math.pi], x, [x[1] + 2 * math.pi]])
    ext_f = np.concatenate([[f[-2]], f, [f[1]]])
    scipy = PchipInterpolator(ext_x, ext_f).derivative()(x)
    np.testing.assert_allclose(ours, scipy, rtol=1e-12, atol=1e-12)


def test_opening_interpolation_is_exact_for_a_head_quadratic_in_the_nozzle_variable():
    """WH = a + b/Y + c/Y^2 at every x (the Euler runner's form): exact between the rows."""
    a, b, c = 0.3, -0.2, 0.05
    openings = (0.05, 0.1, 0.3, 0.6, 1.0, 1.4)
    xs = COARSE_GRID
    rows = [tuple(a + b / y + c / y**2 + 0.0 * x for x in xs) for y in openings]
    t = suter.SuterTable(openings, xs, tuple(rows), tuple(rows))
    for y in np.linspace(0.05, 1.4, 37):
        assert t.values(1.0, y)[0] == pytest.approx(a + b / y + c / y**2, rel=1e-12)


def test_small_table_round_trips_through_its_file(tmp_path):
    t = small_table()
    path = suter_file.write_table(t, tmp_path / "t.csv", ["a comment"])
    again = suter_file.read_table(path)
    assert (again.openings, again.x, again.WH, again.WB) == (t.openings, t.x, t.WH, t.WB)


def malformed(lines):
    return "\n".join(lines) + "\n"


def refused(text: str) -> CharacteristicTableError:
    with pytest.raises(CharacteristicTableError) as info:
        suter_file.parse_table(text, "t.csv")
    message = str(info.value)
    assert "\n" not in message and message.startswith("t.csv: ")
    return info.value


def test_malformed_tables_are_refused_naming_row_and_column():
    lines = table_lines()
    # NaN in WB of the row of opening 0.8, x index 3 (data row = index, its line index + 1)
    i = data_line(lines, 0, 3)
    e = refused(malformed(replace_field(lines, i, 3, "nan")))
    assert (e.row, e.line, e.column) == (i, i + 1, "WB") and "finite" in e.expected
    assert str(e).startswith(f"t.csv: row {i} (line {i + 1}), column WB: ")
    e = refused(malformed(replace_field(lines, i, 1, "abc")))
    assert (e.row, e.column) == (i, "x") and "'abc'" in e.expected
    # a non-monotone opening column: opening 1.0's block moved before 0.8's
    swapped = [lines[0], *lines[26:51], *lines[1:26], *lines[51:]]
    e = refused(malformed(swapped))
    assert (e.row, e.line, e.column) == (26, 27, "opening") and "non-monotone" in e.expected
    # a gap in x: a row missing in the middle of a block (steps of 15 deg become 30)
    gap = lines[: data_line(lines, 1, 5)] + lines[data_line(lines, 1, 6) :]
    e = refused(malformed(gap))
    assert (e.row, e.column) == (data_line(lines, 1, 5), "x") and "gap" in e.expected
    # a gap at the end: the last block stops short of 2 pi
    e = refused(malformed(lines[:-3]))
    assert e.column == "x" and "gap" in e.expected and "2 pi" in e.expected
    # too few points: one opening
    e = refused(malformed(lines[:26]))
    assert (e.row, e.column) == (25, "opening") and "too few points" in e.expected
    # too few points on the grid
    few = suter.tabulate(runner_function(), (0.8, 1.0), tuple(i * math.pi / 12 for i in range(25)))
    sparse = [ln for j, ln in enumerate(table_lines(few)) if j == 0 or (j - 1) % 25 not in (1,)]
    e = refused(malformed(sparse))
    assert e.column == "x"
    # a table without the rated point: openings below 1, or not per-unit of the rated point
    e = refused(malformed(table_lines(small_table((0.5, 0.8, 0.9)))))
    assert e.column == "opening" and "rated point" in e.expected
    scaled = [lines[0]] + [
        ",".join([*ln.split(",")[:2], repr(1.1 * float(ln.split(",")[2])), ln.split(",")[3]])
        for ln in lines[1:]
    ]
    e = refused(malformed(scaled))
    assert e.column == "WH" and "rated point" in e.expected
    assert e.row == data_line(lines, 1, 15)  # the row of opening 1 at x = 5 pi/4
    # the header and the number of fields
    e = refused(malformed(["opening,x,WH", *lines[1:]]))
    assert (e.row, e.line, e.column) == (0, 1, "header")
    assert str(e).startswith("t.csv: line 1, column header: ")
    e = refused(malformed(replace_field(lines, i, 3, "1,2")))
    assert (e.row, e.column) == (i, "WB") and "4 fields" in e.expected
    e = refused("# nothing\n")
    assert (e.row, e.line, e.column) == (0, 0, "header")
    assert str(e) == "t.csv: column header: no header opening,x,WH,WB"


def test_monotone_root_is_safeguarded():
    # Newton alone overshoots atan far from its root
    root = ch.monotone_root(lambda x: (math.atan(x - 3.0), 1 / (1 + (x - 3.0) ** 2)), -20.0, "x")
    assert root == pytest.approx(3.0, abs=1e-12)
    # a zero derivative at the guess
    root = ch.monotone_root(lambda x: (x**3 - 8.0, 3 * x * x), 0.0, "x")
    assert root == pytest.approx(2.0, abs=1e-12)
    with pytest.raises(ModelRangeError, match="the y did not converge"):
        ch.monotone_root(lambda x: (math.exp(x) + 1.0, math.exp(x)), 0.0, "y")


def test_column_step_is_second_order_and_settles_at_the_inlet_head(table):
    n, y, T_w = 1.2, 0.6, 2.0
    q_eq = brentq(lambda q: ch.characteristic_head(table, q, n, y) - 1.0, 0.0, 2.0)

    def run(h: float, q: float = 0.8, span: float = 0.4) -> float:
        for _ in range(round(span / h)):
            q = ch.column_step(table, q, n, y, 1.0, T_w, h)
        return q

    errors = [abs(run(h) - run(1e-4)) for h in (0.04, 0.02, 0.01)]
    assert 3.5 < errors[0] / errors[1] < 4.5 and 3.5 < errors[1] / errors[2] < 4.5
    assert run(0.01, span=60.0) == pytest.approx(q_eq, abs=1e-12)
    # stiff where the vanes nearly close: the substeps shrink with the stiffness, and a
    # step from twice the equilibrium flow lands on it without overshooting
    for tiny in (1e-3, 1e-4):
        q_tiny = brentq(lambda q, y=tiny: ch.characteristic_head(table, q, n, y) - 1.0, 0.0, 1.0)
        block = CharacteristicPenstockTurbineModel(table, T_w, "per-unit")
        block.flow = 2.0 * q_tiny
        block.step(n, tiny, 0.01, 0.005)
        assert q_tiny <= block.flow < 1.01 * q_tiny
        count, _ = ch.column_substeps(0.01, 0.005, table, 2.0 * q_tiny, n, tiny, T_w)
        assert count > 2
    assert ch.column_step(table, 0.5, n, 0.0, 1.0, T_w, 0.01) == 0.0


def test_turbine_node_meets_the_characteristic_and_the_c_plus_line(table):
    B, H_r, Q_r = 17.3, 60.0, 27.7
    for c_plus, n, y, guess in [
        (540.0, 1.0, 1.0, 1.0),
        (700.0, 1.6, 0.3, 0.9),
        (300.0, -0.5, 0.05, 0.0),
    ]:
        head, flow = ch.turbine_node(table, c_plus, B, n, y, H_r, Q_r, guess)
        assert head == pytest.approx(c_plus - B * flow, rel=1e-14)
        assert head / H_r == pytest.approx(
            ch.characteristic_head(table, flow / Q_r, n, y), abs=1e-12
        )
    assert ch.turbine_node(table, 500.0, B, 1.0, 0.0, H_r, Q_r, 0.3) == (500.0, 0.0)


def test_nozzle_law_below_the_smallest_opening(table):
    y0 = table.openings[0]
    for q, n in [(0.02, 1.0), (-0.01, 1.4), (0.03, -0.5)]:
        # continuous at Y_0
        assert ch.characteristic_head(table, q, n, y0 * (1 - 1e-12)) == pytest.approx(
            ch.characteristic_head(table, q, n, y0), rel=1e-9
        )
        assert ch.characteristic_torque(table, q, n, y0 * (1 - 1e-12)) == pytest.approx(
            ch.characteristic_torque(table, q, n, y0), rel=1e-9, abs=1e-12
        )
    # closing: the torque tends to the zero-flow torque, the disc friction of the runner
    runner = francis.fit5_runner()
    disc = -runner.k_d * runner.omega_r**2 / runner.M_r
    assert ch.zero_flow_torque(table, 1.0) == pytest.approx(disc, rel=1e-6)
    assert ch.zero_flow_torque(table, -1.0) == pytest.approx(-disc, rel=1e-6)
    assert ch.characteristic_torque(table, 0.3, 1.0, 0.0) == ch.zero_flow_torque(table, 1.0)
    m = [ch.characteristic_torque(table, 1.3 * y, 1.0, y) for y in (1e-3, 1e-5)]
    assert abs(m[1] - disc) < abs(m[0] - disc) < 2e-3


@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
def test_rigid_block_is_steady_at_rated_and_closed_vanes_stop_the_flow(table, formulation):
    rated = 0.0 if formulation == "deviation" else 1.0
    block = CharacteristicPenstockTurbineModel(table, 2.0, formulation)
    torque, flow, head = block.outputs(rated, rated)
    assert (torque, flow, head) == pytest.approx((rated, rated, rated), abs=1e-15)
    block.step(rated, rated, 1.0, 0.005)
    assert block.flow == pytest.approx(rated, abs=1e-13)
    closed = rated - 1.0
    block.step(rated, closed, 0.01, 0.005)
    torque, flow, head = block.outputs(rated, closed)
    assert flow == closed  # no flow
    # the column stopped within the step: its mean head is the rigid column's water hammer
    assert head == pytest.approx(rated + 2.0 * 1.0 / 0.01, rel=1e-12)
    block.step(rated, closed, 0.01, 0.005)
    torque, flow, head = block.outputs(rated, closed)
    assert head == rated  # the column at rest: the inlet head
    assert torque == pytest.approx(ch.zero_flow_torque(table, 1.0) - (1.0 - rated))
    with pytest.raises(ValueError, match="T_w"):
        CharacteristicPenstockTurbineModel(table, 0.0, formulation)


def test_eq3_table_is_the_surface_cluster_at_rated_head():
    """The table of Eq. 3 (tools/eq3_table.py) is the paper's surface cluster wherever it is
    defined in the first quadrant at rated head: the same flow and torque, the same runaway
    speed (docs/characteristic.md, The table of Eq. 3)."""
    from hydrocosim.fmus.physics import turbine

    path = ROOT / "scenarios" / "turbine" / "eq3-paper.csv"
    table = suter_file.read_table(path)
    script = runpy.run_path(str(ROOT / "tools" / "eq3_table.py"))
    again = script["eq3_table"]()
    np.testing.assert_allclose(again.WH, table.WH, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(again.WB, table.WB, rtol=1e-12, atol=1e-15)
    paper = turbine.SurfaceCluster.paper()
    for y in (0.3, 0.6, 0.72, 0.85, 0.93, 1.0, 1.1):
        for x in (0.2, 0.6, 1.0, 1.4, 1.8):
            flow, torque = turbine.steady_characteristic(paper, x, y, 1.0)
            if flow <= 0.0:
                continue
            q = brentq(lambda q, x=x, y=y: ch.characteristic_head(table, q, x, y) - 1.0, 1e-3, 3.0)
            assert q == pytest.approx(flow, abs=2e-4)
            assert ch.characteristic_torque(table, q, x, y) == pytest.approx(torque, abs=2e-4)

    def torque_at_rated_head(model, x):
        if model == "table":
            q = brentq(lambda q: ch.characteristic_head(table, q, x, 1.0) - 1.0, 1e-3, 3.0)
            return ch.characteristic_torque(table, q, x, 1.0)
        return turbine.steady_characteristic(paper, x, 1.0, 1.0)[1]

    runaway = [
        brentq(lambda x, m=m: torque_at_rated_head(m, x), 1.0, 4.0) for m in ("table", "eq3")
    ]
    assert runaway[0] == pytest.approx(runaway[1], rel=1e-3)
