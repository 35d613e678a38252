"""The table of the bundled plants in docs/plant.md, made from the records of
``hydrocosim suite scenarios/plant --json FILE`` by
:func:`hydrocosim.unit.plant_summary.plant_table` (one row per unit of every plant, keyed by
scenario and unit).

Run from the repository root: ``python docs/plant_table.py --json plants.json`` (the records
written before), or ``python docs/plant_table.py --jobs 2`` (runs the suite first, about three
minutes with the native FMUs on two cores).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import pandas as pd

COLUMNS = {
    "scenario": "plant",
    "unit": "unit",
    "mode": "governor",
    "speed_rise_%": "speed rise %",
    "speed_drop_%": "speed drop %",
    "head_rise_%": "head rise %",
    "rotor_mm": "rotor max mm",
    "verdict": "verdict",
    "upsurge_m": "upsurge m",
    "t_upsurge": "at s",
    "downsurge_m": "downsurge m",
    "t_downsurge": "at s ",
}


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, bool):
        return "pass" if v else "FAIL"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 0.01 and v != 0 else f"{v:.2f}"
    return str(v).removesuffix(".toml")


def markdown(frame: pd.DataFrame) -> str:
    """The rows of ``plant_table`` as a Markdown table (the plant's surges on its first row)."""
    rows = ["| " + " | ".join(COLUMNS.values()) + " |", "|" + "---|" * len(COLUMNS)]
    last = None
    for _, r in frame.iterrows():
        cells = [_cell(r[k]) for k in COLUMNS]
        if r["scenario"] == last:  # one plant's tank: on its first row
            cells[0] = ""
            cells[-4:] = [""] * 4
        last = r["scenario"]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def main() -> None:
    from hydrocosim.unit.plant_summary import plant_table

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", type=Path, help="records of hydrocosim suite --json")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    if args.json is not None:
        records = json.loads(args.json.read_text())
    else:
        import hydrocosim

        records = hydrocosim.suite("scenarios/plant", jobs=args.jobs, fmus="native").records
    print(markdown(plant_table(records)))


if __name__ == "__main__":
    main()
