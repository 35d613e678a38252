"""Bad input of ``hydrocosim turbine fit``: a malformed characteristic (a missing column, NaN,
text, a gap, openings out of order or out of range, too few openings in a region, a table that
does not determine the surfaces) or rated-point file, and bad options, each refused in one
line naming the file, the row and the column (or the key, the option), exit 2, nothing
written."""

from __future__ import annotations

import numpy as np
import pytest

from hydrocosim import cli
from hydrocosim.errors import EXIT_BAD_INPUT, ScenarioError
from hydrocosim.fmus.physics.turbine import SurfaceCluster, characteristic_table
from hydrocosim.unit.runner_table import read_runner_table

HEADER = "opening,speed,head,flow,torque"


def good_lines(heads=(0.9, 1.1)) -> list[str]:
    table = characteristic_table(
        SurfaceCluster.paper(), np.round(np.linspace(0.1, 1.0, 10), 12), [0.8, 1.0, 1.2], heads
    )
    return [",".join(repr(float(v)) for v in row) for row in table.to_numpy()]


def edit(row: int, column: int, value: str) -> list[str]:
    """The good table with one cell changed (data row ``row``, counted from 1)."""
    lines = good_lines()
    cells = lines[row - 1].split(",")
    cells[column] = value
    lines[row - 1] = ",".join(cells)
    return lines


CASES = {
    "missing column": (
        [",".join(line.split(",")[:4]) for line in good_lines()],
        "opening,speed,head,flow",
        "column torque: missing; expected the columns opening, speed, head, flow, torque",
    ),
    "NaN": (
        edit(5, 3, "nan"),
        HEADER,
        "row 5 (line 6), column flow: expected a finite number, got 'nan'",
    ),
    "text": (edit(7, 1, "fast"), HEADER, "row 7 (line 8), column speed: expected a finite number"),
    "empty cell": (
        edit(9, 4, ""),
        HEADER,
        "row 9 (line 10), column torque: expected a finite number, got an empty cell",
    ),
    "opening out of order": (
        edit(20, 0, "0.05"),
        HEADER,
        "row 20 (line 21), column opening: expected the openings in order (non-decreasing, the "
        "rows grouped by opening), got 0.05 after 0.4",
    ),
    "opening out of range": (
        edit(1, 0, "-0.1"),
        HEADER,
        "row 1 (line 2), column opening: expected a per-unit opening in [0, 2]",
    ),
    "head not positive": (
        edit(3, 2, "0"),
        HEADER,
        "row 3 (line 4), column head: expected a head > 0 pu, got 0",
    ),
    "a single head": (
        good_lines(heads=(1.0,)),
        HEADER,
        "column head: the torque surface is not determined (rank 8 of 9): the table has "
        "3 speeds (at least 3), 1 heads (at least 2)",
    ),
    "ragged row": (
        [*good_lines()[:4], good_lines()[4] + ",1.0", *good_lines()[5:]],
        HEADER,
        "(syntax): not a CSV table",
    ),
}


def run(tmp_path, capsys, lines, header, *options):
    path = tmp_path / "runner.csv"
    path.write_text("\n".join([header, *lines]) + "\n")
    out = tmp_path / "runner-set.toml"
    code = cli.main(["turbine", "fit", str(path), "-o", str(out), *options])
    err = capsys.readouterr().err
    return code, err, path, out


@pytest.mark.parametrize("name", list(CASES))
def test_a_malformed_characteristic_is_one_line_naming_file_row_and_column(tmp_path, capsys, name):
    lines, header, expected = CASES[name]
    code, err, path, out = run(tmp_path, capsys, lines, header)
    assert code == EXIT_BAD_INPUT
    assert err.count("\n") == 1 and err.startswith(f"hydrocosim: error: {path}: "), err
    assert expected in err
    assert not out.exists() and not (tmp_path / "runner-set-fit").exists()


def test_too_few_openings_in_a_region_name_its_rows(tmp_path, capsys):
    lines = [line for line in good_lines() if not 0.65 < float(line.split(",")[0]) < 0.85]
    code, err, path, _ = run(tmp_path, capsys, lines, HEADER, "--regions", "0.6,0.85")
    assert code == EXIT_BAD_INPUT
    assert (
        f"{path}: rows 31-36, column opening: region 2 (0.6 <= opening < 0.85) has 6 rows at 1 "
        "openings; expected at least 2 openings in each of the 3 regions"
    ) in err
    # auto:3 finds no limits that leave two openings in each region of a three-opening table
    few = [line for line in good_lines() if line.split(",")[0] in ("0.1", "0.5", "1.0")]
    code, err, _, _ = run(tmp_path, capsys, few, HEADER)
    assert code == EXIT_BAD_INPUT and "column opening: no region limits leave 2 openings" in err


UNIT_HEADER = "opening,n11,Q11,M11"
UNIT_ROWS = [f"{y},{n},{0.9 * y},{500 * y - n}" for y in (0.5, 0.8, 1.0) for n in (60, 70, 80)]


@pytest.mark.parametrize(
    ("toml", "expected"),
    [
        (None, "runner.toml: (file): file does not exist; a unit-quantity table"),
        ("n_r = 300.0\nH_r = 100.0\n", "runner.toml: D: required (m)"),
        ("D = 2.5\nn_r = -3.0\nH_r = 100.0\n", "runner.toml: n_r: expected a number > 0 rpm"),
        ("D = 2.5\nn_r = 300.0\nH_r = 100.0\nspeed = 1\n", "runner.toml: speed: unknown key"),
        ("D = 2.5\nn_r = 300.0\nH_r = 100.0\nheads = [1.0]\n", "runner.toml: heads: expected"),
        # n11_r = 300 * 2.5 / 10 = 75 lies inside; 1000 rpm gives 250, outside
        (
            "D = 2.5\nn_r = 1000.0\nH_r = 100.0\n",
            "runner.csv: column n11: the rated point "
            "n11_r = n_r D/sqrt(H_r) = 250 at opening 1 must lie within the rows of opening 1 "
            "(n11 60 to 80, distinct)",
        ),
    ],
)
def test_a_bad_rated_point_file_names_its_key(tmp_path, capsys, toml, expected):
    if toml is not None:
        (tmp_path / "runner.toml").write_text(toml)
    code, err, _, out = run(tmp_path, capsys, UNIT_ROWS, UNIT_HEADER)
    assert code == EXIT_BAD_INPUT and err.count("\n") == 1
    assert expected in err, err
    assert not out.exists()


def test_a_good_unit_table_reads(tmp_path):
    (tmp_path / "runner.csv").write_text("\n".join([UNIT_HEADER, *UNIT_ROWS]) + "\n")
    (tmp_path / "runner.toml").write_text("D = 2.5\nn_r = 300.0\nH_r = 100.0\n")
    table = read_runner_table(tmp_path / "runner.csv")
    assert table.kind == "unit" and len(table.frame) == 9 * 5  # the five default heads
    # n11_r = 300 rpm * 2.5 m / sqrt(100 m) = 75; Q11 = 0.9 Y; M11 = 500 Y - n11: at the rated
    # opening Q = Q11/0.9 sqrt(H), M = (500 - n11)/(500 - 75) H, X = n11/75 sqrt(H)
    rated = table.frame[table.frame["opening"] == 1.0]
    H = rated["head"].to_numpy()
    n11 = rated["speed"].to_numpy() / np.sqrt(H) * 75.0
    np.testing.assert_allclose(rated["flow"], np.sqrt(H), rtol=1e-12)
    np.testing.assert_allclose(rated["torque"], (500.0 - n11) / 425.0 * H, rtol=1e-12)
    np.testing.assert_allclose(np.unique(np.round(n11, 9)), [60.0, 70.0, 80.0])


@pytest.mark.parametrize(
    ("options", "expected"),
    [
        (["--regions", "0.9,0.6"], "command line: --regions: expected two limits 0 < y_b1 < y_b2"),
        (["--regions", "auto:4"], "command line: --regions: the surface-cluster turbine has 3"),
        (["--base", "table9"], "command line: --base: expected one of table1"),
    ],
)
def test_bad_options_are_blamed_on_the_command_line(tmp_path, capsys, options, expected):
    code, err, _, out = run(tmp_path, capsys, good_lines(), HEADER, *options)
    assert code == EXIT_BAD_INPUT and expected in err and not out.exists()


def test_the_output_must_be_a_parameter_set_file_and_not_the_input(tmp_path, capsys):
    path = tmp_path / "runner.csv"
    path.write_text("\n".join([HEADER, *good_lines()]) + "\n")
    code = cli.main(["turbine", "fit", str(path), "-o", str(tmp_path / "runner.json")])
    assert code == EXIT_BAD_INPUT
    assert "runner.json: -o: expected a parameter set file name *.toml" in capsys.readouterr().err
    with pytest.raises(ScenarioError, match="report: holds the input"):
        from hydrocosim import turbine_fit

        turbine_fit(path, tmp_path / "x.toml", report=tmp_path)
