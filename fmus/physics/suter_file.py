"""The file of a Suter characteristic (:mod:`.suter`): read, checked, written
(docs/characteristic.md, The table file).

A CSV file with ``#`` comment lines: the header ``opening,x,WH,WB``, then one block of rows per
opening, the openings in increasing order, each block over the same grid of x from 0 to 2 pi
(x = pi + atan2(q, n) [rad]). :func:`read_table` refuses anything else with a
:class:`CharacteristicTableError` naming the file, the row (data rows counted from 1 below the
header, with the file's line) and the column.
The C kernel (``hc_suter.c``) reads the same format with the same checks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from .suter import RATED_X, SuterTable

#: Header of a table file.
COLUMNS = ("opening", "x", "WH", "WB")
#: Largest step of x in a table [rad] (15 deg): a larger one is a gap.
MAX_X_STEP = math.pi / 12.0
#: Fewest openings of a table.
MIN_OPENINGS = 2
#: Fewest points of x per opening (a grid over 2 pi with steps of at most 15 deg has 25).
MIN_POINTS = 25
#: Tolerance of the grid's ends (0, 2 pi), of equal grids and of the periodicity [rad or -].
GRID_TOLERANCE = 1e-9
#: How far the rated point of a table may be off h = m = 1 (relative).
RATED_TOLERANCE = 1e-3
#: Largest table file read [bytes].
MAX_TABLE_BYTES = 16 << 20


class CharacteristicTableError(ValueError):
    """A characteristic table file is malformed: the file, where in it (the data row, counted
    from 1 below the header, and its line; the line alone for the header; neither for the file
    as a whole), the column and what was expected."""

    def __init__(self, file: str, line: int, column: str, expected: str, row: int = 0) -> None:
        self.file, self.line, self.column, self.expected = file, line, column, expected
        self.row = row
        """The data row (1 = the first below the header), 0 for the header or the file."""
        super().__init__(f"{file}: {self.field}: {expected}")

    @property
    def field(self) -> str:
        """``row R (line L), column C``: where in the file, as one field name."""
        if self.row:
            return f"row {self.row} (line {self.line}), column {self.column}"
        if self.line:
            return f"line {self.line}, column {self.column}"
        return f"column {self.column}"


def _number(text: str, file: str, row: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise CharacteristicTableError(
            file, row, column, f"expected a number, got {text.strip()!r}"
        ) from None
    if not math.isfinite(value):
        raise CharacteristicTableError(file, row, column, f"expected a finite number, got {value}")
    return value


def _close_block(
    file: str, opening: float, xs: list[float], wh: list[float], wb: list[float], rows: list[int]
) -> None:
    """Check the end of one opening's block: it reaches 2 pi and is periodic."""
    if abs(xs[-1] - 2.0 * math.pi) > GRID_TOLERANCE:
        raise CharacteristicTableError(
            file,
            rows[-1],
            "x",
            f"a gap in x: the rows of opening {opening!r} end at x = {xs[-1]!r}, expected them "
            f"to reach 2 pi = {2.0 * math.pi!r}",
        )
    for column, values in (("WH", wh), ("WB", wb)):
        if abs(values[-1] - values[0]) > GRID_TOLERANCE * (1.0 + abs(values[0])):
            raise CharacteristicTableError(
                file,
                rows[-1],
                column,
                f"expected {column} at x = 2 pi equal to {column} at x = 0 ({values[0]!r}; x = 0 "
                f"and 2 pi are the same point q = 0, n < 0), got {values[-1]!r}",
            )


def parse_table(text: str, file: str = "<table>") -> SuterTable:
    """The table of a file's text; :class:`CharacteristicTableError` if it is malformed.

    Checked, each naming the row and column: the header; four finite numbers a
    row; openings > 0, in increasing order, one block of rows each; in every block x from 0 to
    2 pi, increasing, with steps of at most :data:`MAX_X_STEP` (a larger step is a gap), the
    grid of the first block, WH and WB equal at both ends; at least :data:`MIN_OPENINGS`
    openings; and the rated point: opening 1 within the table's openings and
    h = 2 WH, m = 2 WB at q = n = 1 equal to 1 within :data:`RATED_TOLERANCE`.
    """
    data_rows: dict[int, int] = {}  # line -> data row, for the messages
    try:
        return _parse(text, file, data_rows)
    except CharacteristicTableError as exc:
        if exc.row or exc.line not in data_rows:
            raise
        raise CharacteristicTableError(
            exc.file, exc.line, exc.column, exc.expected, data_rows[exc.line]
        ) from None


def _parse(text: str, file: str, data_rows: dict[int, int]) -> SuterTable:
    header = False
    openings: list[float] = []
    blocks: list[tuple[list[float], list[float], list[float], list[int]]] = []
    last_row = 0
    for number, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = [f.strip() for f in stripped.split(",")]
        if not header:
            if tuple(fields) != COLUMNS:
                raise CharacteristicTableError(
                    file,
                    number,
                    "header",
                    f"expected the header {','.join(COLUMNS)}, got {stripped!r}",
                )
            header = True
            continue
        data_rows[number] = len(data_rows) + 1
        if len(fields) != len(COLUMNS):
            column = COLUMNS[min(len(fields), len(COLUMNS) - 1)]
            raise CharacteristicTableError(
                file, number, column, f"expected 4 fields {','.join(COLUMNS)}, got {len(fields)}"
            )
        y, x, wh, wb = (_number(f, file, number, c) for f, c in zip(fields, COLUMNS, strict=True))
        last_row = number
        if not y > 0.0:
            raise CharacteristicTableError(
                file, number, "opening", f"expected an opening > 0, got {y!r}"
            )
        if openings and y < openings[-1]:
            raise CharacteristicTableError(
                file,
                number,
                "opening",
                f"non-monotone opening column: expected the openings in increasing order, one "
                f"block of rows each, got {y!r} after {openings[-1]!r}",
            )
        if not openings or y > openings[-1]:
            if blocks:
                _close_block(file, openings[-1], *blocks[-1])
            if abs(x) > GRID_TOLERANCE:
                raise CharacteristicTableError(
                    file,
                    number,
                    "x",
                    f"expected the rows of opening {y!r} to start at x = 0, got {x!r}",
                )
            openings.append(y)
            blocks.append(([], [], [], []))
        else:
            prev = blocks[-1][0][-1]
            if not x > prev:
                raise CharacteristicTableError(
                    file,
                    number,
                    "x",
                    f"expected x increasing within an opening, got {x!r} after {prev!r}",
                )
            if x - prev > MAX_X_STEP + GRID_TOLERANCE:
                raise CharacteristicTableError(
                    file,
                    number,
                    "x",
                    f"a gap in x: a step of {x - prev:.6g} rad from {prev!r} to {x!r}, expected "
                    f"steps of at most pi/12 (15 deg)",
                )
        xs, whs, wbs, rows = blocks[-1]
        if len(blocks) > 1:
            grid = blocks[0][0]
            k = len(xs)
            if k >= len(grid) or abs(x - grid[k]) > GRID_TOLERANCE:
                expected = f"x = {grid[k]!r}" if k < len(grid) else f"no more than {len(grid)} rows"
                raise CharacteristicTableError(
                    file,
                    number,
                    "x",
                    f"expected {expected}, the grid of the first opening, got {x!r}",
                )
        xs.append(x)
        whs.append(wh)
        wbs.append(wb)
        rows.append(number)
    if not header:
        raise CharacteristicTableError(file, 0, "header", f"no header {','.join(COLUMNS)}")
    if len(openings) < MIN_OPENINGS:
        raise CharacteristicTableError(
            file,
            last_row,
            "opening",
            f"too few points: {len(openings)} opening(s), expected at least {MIN_OPENINGS}",
        )
    _close_block(file, openings[-1], *blocks[-1])
    if len(blocks[-1][0]) != len(blocks[0][0]):
        raise CharacteristicTableError(
            file, last_row, "x", f"expected {len(blocks[0][0])} rows, the grid of the first opening"
        )
    if len(blocks[0][0]) < MIN_POINTS:
        raise CharacteristicTableError(
            file,
            blocks[0][3][-1],
            "x",
            f"too few points: {len(blocks[0][0])} values of x, expected at least {MIN_POINTS}",
        )
    table = SuterTable(
        tuple(openings),
        tuple(blocks[0][0]),
        tuple(tuple(b[1]) for b in blocks),
        tuple(tuple(b[2]) for b in blocks),
        file,
    )
    _check_rated_point(table, blocks)
    return table


def _check_rated_point(
    table: SuterTable, blocks: list[tuple[list[float], list[float], list[float], list[int]]]
) -> None:
    ys = table.openings
    nearest = min(range(len(ys)), key=lambda k: abs(ys[k] - 1.0))
    xs = table.x
    row = blocks[nearest][3][min(range(len(xs)), key=lambda i: abs(xs[i] - RATED_X))]
    if not ys[0] <= 1.0 <= ys[-1]:
        raise CharacteristicTableError(
            table.source,
            row,
            "opening",
            f"the table does not contain the rated point: openings {ys[0]!r} to {ys[-1]!r}, "
            f"expected them to include the rated opening 1",
        )
    wh, wb, _, _ = table.values(RATED_X, 1.0)
    for column, value, name in (("WH", wh, "head h"), ("WB", wb, "torque m")):
        if not abs(2.0 * value - 1.0) <= RATED_TOLERANCE:
            raise CharacteristicTableError(
                table.source,
                row,
                column,
                f"the table does not contain the rated point: the {name} = 2 {column} = "
                f"{2.0 * value:.6g} at q = n = 1 and opening 1, expected 1 (per-unit of the rated "
                f"point) within {RATED_TOLERANCE:g}",
            )


def read_table(path: Path | str) -> SuterTable:
    """The table of a file (:func:`parse_table`); :class:`CharacteristicTableError` if it is
    malformed, ``OSError`` if it cannot be read."""
    path = Path(path)
    file = str(path)
    if path.stat().st_size > MAX_TABLE_BYTES:
        raise CharacteristicTableError(
            file, 0, "file", f"expected at most {MAX_TABLE_BYTES >> 20} MiB, the file is larger"
        )
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CharacteristicTableError(file, 0, "file", f"expected UTF-8 text: {exc}") from None
    return parse_table(text, file)


def table_text(table: SuterTable, comments: Sequence[str] = ()) -> str:
    """The file text of a table: ``#`` comment lines, the header, one row per (opening, x), every
    number in its shortest exact form (``repr``), so that reading it back gives the same table."""
    lines = [f"# {c}" if c else "#" for c in comments]
    lines.append(",".join(COLUMNS))
    for k, y in enumerate(table.openings):
        for i, x in enumerate(table.x):
            lines.append(f"{y!r},{x!r},{table.WH[k][i]!r},{table.WB[k][i]!r}")
    return "\n".join(lines) + "\n"


def write_table(table: SuterTable, path: Path | str, comments: Sequence[str] = ()) -> Path:
    """Write :func:`table_text` to ``path`` and return it."""
    path = Path(path)
    path.write_text(table_text(table, comments), encoding="utf-8")
    return path
