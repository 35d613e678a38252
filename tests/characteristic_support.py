"""Helpers of the characteristic-turbine tests: small Suter tables of the Francis runner of
``fit5`` and their text, to corrupt one cell at a time."""

from __future__ import annotations

import math
from pathlib import Path

from hydrocosim.fmus.physics import francis, suter, suter_file

ROOT = Path(__file__).resolve().parents[1]
FRANCIS_TABLE = ROOT / "scenarios" / "turbine" / "francis-fit5.csv"
"""The shipped table of the runner of fit5."""
COARSE_GRID = tuple(i * math.pi / 12.0 for i in range(25))
"""x every 15 deg: the coarsest grid a table may have (it holds the rated x = 5 pi/4)."""


def runner_function():
    """(q, n, Y) -> (h, m) of the runner of fit5."""
    runner = francis.fit5_runner()
    return lambda q, n, y: francis.per_unit_head_torque(runner, q, n, y)


def small_table(openings=(0.8, 1.0, 1.2), grid=COARSE_GRID) -> suter.SuterTable:
    """A valid table of the runner on a few openings and a coarse grid."""
    return suter.tabulate(runner_function(), openings, grid)


def table_lines(table: suter.SuterTable | None = None) -> list[str]:
    """The lines of a table file (no comments): the header at line 1, data from line 2."""
    return suter_file.table_text(table or small_table()).splitlines()


def data_line(lines: list[str], opening_index: int, x_index: int, points: int = 25) -> int:
    """Index in ``lines`` of the row of opening ``opening_index`` and x ``x_index``."""
    return 1 + opening_index * points + x_index


def replace_field(lines: list[str], index: int, column: int, text: str) -> list[str]:
    """``lines`` with field ``column`` of line ``index`` replaced by ``text``."""
    out = list(lines)
    fields = out[index].split(",")
    fields[column] = text
    out[index] = ",".join(fields)
    return out
