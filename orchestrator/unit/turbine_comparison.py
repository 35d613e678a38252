"""What the surface-cluster method costs: the paper's turbine, the surface-cluster fit of a
runner's characteristic and the characteristic itself, case by case, from the records of
``hydrocosim suite --json`` (docs/characteristic.md, What the method costs).

:func:`comparison_table` takes the records of each variant (``paper``, ``fit``,
``characteristic``) and gives one row per case with each variant's speed rise, head rise
[% of rated, maxima over the whole run], rotor amplitude [mm, the metric window: [0, T_close]
for a closure law] and the time of its first passage through the shaft's critical speed [s];
:func:`comparison_markdown` writes it as the table of the docs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

VARIANTS = ("paper", "eq3", "fit", "characteristic")
"""The variants in the table's column order: the paper's surface cluster, the characteristic
turbine on the table of that surface cluster (Eq. 3), the surface-cluster fit of a runner's
characteristic, and the characteristic turbine on that runner's table."""
LABELS = {"paper": "paper", "eq3": "Eq. 3 table", "fit": "fit", "characteristic": "characteristic"}
"""How the Markdown table heads each variant."""
QUANTITIES = (
    ("speed_rise_%", "speed rise [%]"),
    ("head_rise_%", "head rise [%]"),
    ("rotor_mm", "rotor amplitude [mm]"),
    ("critical_s", "critical speed passed at [s]"),
)
"""(column suffix, heading) of each quantity."""


def _case_order(case: str) -> tuple[int, float, str]:
    """Closure laws (1.1 ... 4.2) first in number order, then the load cases."""
    try:
        return (0, float(case), case)
    except ValueError:
        return (1, 0.0, case)


def quantities(rec: Mapping[str, Any]) -> dict[str, float | None]:
    """The four quantities of one record (None where it has none: an incomplete run, a shaft
    that never reaches its critical speed)."""
    rated = 1.0 if rec.get("formulation") == "per-unit" else 0.0
    speed, head = rec.get("speed_max"), rec.get("head_max")
    passages = rec.get("critical_passage_times") or []
    return {
        "speed_rise_%": None if speed is None else 100.0 * (speed - rated),
        "head_rise_%": None if head is None else 100.0 * (head - rated),
        "rotor_mm": rec.get("rotor_amplitude_max"),
        "critical_s": float(passages[0]) if passages else None,
    }


def comparison_table(variants: Mapping[str, Sequence[Mapping[str, Any]]]) -> pd.DataFrame:
    """One row per case of the records of each variant (``{"paper": [...], "fit": [...],
    "characteristic": [...]}``, each the list of ``suite --json``), columns ``case`` and
    ``<variant> <quantity>`` for every variant given (:data:`VARIANTS` order first).

    A variant's records are keyed by their case; two records of one case in one variant are
    refused (``ValueError``), a case missing from a variant is blank there. A run that stopped
    early keeps its quantities up to there, with ``<variant> complete`` false.
    """
    chosen = [v for v in VARIANTS if v in variants] + [v for v in variants if v not in VARIANTS]
    by_case: dict[str, dict[str, dict[str, Any]]] = {}
    for variant in chosen:
        for rec in variants[variant]:
            if rec.get("case") is None:
                continue
            case = str(rec["case"])
            entry = by_case.setdefault(case, {})
            if variant in entry:
                raise ValueError(f"two records of case {case!r} among the {variant} records")
            entry[variant] = {**quantities(rec), "complete": bool(rec.get("complete"))}
    rows = []
    for case in sorted(by_case, key=_case_order):
        row: dict[str, Any] = {"case": case}
        for key, _ in QUANTITIES:
            for variant in chosen:
                row[f"{variant} {key}"] = by_case[case].get(variant, {}).get(key)
        for variant in chosen:
            row[f"{variant} complete"] = by_case[case].get(variant, {}).get("complete")
        rows.append(row)
    return pd.DataFrame(rows)


def _cell(value: Any, digits: int) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:.{digits}f}"


def comparison_markdown(table: pd.DataFrame) -> str:
    """The table as Markdown: per case, each quantity for each variant (``–``: none; ``*``: a
    run that stopped early, its quantities up to there)."""
    variants = [c.split(" ")[0] for c in table.columns if c.endswith(" speed_rise_%")]
    head = ["case"]
    for _, title in QUANTITIES:
        head += [f"{title}, {LABELS.get(v, v)}" for v in variants]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    digits = {"speed_rise_%": 1, "head_rise_%": 1, "rotor_mm": 3, "critical_s": 1}
    early = False
    for row in table.to_dict("records"):
        cells = [str(row["case"])]
        for key, _ in QUANTITIES:
            for v in variants:
                cell = _cell(row[f"{v} {key}"], digits[key])
                if row.get(f"{v} complete") is False and cell != "–":
                    cell += "\\*"
                    early = True
                cells.append(cell)
        lines.append("| " + " | ".join(cells) + " |")
    if early:
        lines += ["", "\\* the run stopped early (its record's error): the values up to there."]
    return "\n".join(lines) + "\n"
