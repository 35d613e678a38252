"""(g) A plant of four units, as a section of ``run.py``: the 60-s load step on one unit of
``scenarios/plant/4-unit/load-step.toml`` (13 native FMUs: four units and the Waterway) against
the unit alone, the 60-s load step ``scenarios/load/decrease-10.toml`` (3 native FMUs), both at
10 ms with Gauss-Seidel and extrapolation, timed in this process (warm, best of the repeats,
loading and initialisation included). Key ``plant4_vs_unit_ratio``: plant / unit, wall time
(CPU time beside it, the steadier figure on a shared machine)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from framework import ROOT, Context, Row, Section, Target, fmt, ratio
from native import _timed, native_run

PLANT = ROOT / "scenarios/plant/4-unit/load-step.toml"
UNIT = ROOT / "scenarios/load/decrease-10.toml"


def plant_figures(repeat: int = 3) -> dict[str, Any]:
    """Wall and CPU time of the 4-unit plant and of the unit alone, and their ratios."""
    native_run(PLANT)  # the native FMUs built and loaded once before anything is timed
    plant_wall, plant_cpu, frame = _timed(lambda: native_run(PLANT), repeat)
    unit_wall, unit_cpu, _ = _timed(lambda: native_run(UNIT), repeat)
    return {
        "plant": str(PLANT.relative_to(ROOT)),
        "unit": str(UNIT.relative_to(ROOT)),
        "steps": len(frame) - 1,
        "blocks": 13,
        "plant_wall_s": plant_wall,
        "unit_wall_s": unit_wall,
        "plant_cpu_s": plant_cpu,
        "unit_cpu_s": unit_cpu,
        "ratio": ratio(plant_wall, unit_wall),
        "ratio_cpu": ratio(plant_cpu, unit_cpu),
    }


def measure_plant(ctx: Context) -> None:
    res = ctx.res
    res["plant"] = plant_figures(ctx.repeats)
    res["plant4_vs_unit_ratio"] = res["plant"]["ratio"]


def rows_plant(res: dict[str, Any]) -> list[Row]:
    p = res.get("plant")
    if not p:
        return []
    return [
        (f"(g) plant of 4 units, {Path(p['plant']).name}, {p['steps']} steps", "plant", "unit"),
        ("native FMUs", f"{p['blocks']}", "3"),
        ("wall time (warm process) [s]", fmt(p["plant_wall_s"]), fmt(p["unit_wall_s"])),
        ("CPU time of the process [s]", fmt(p["plant_cpu_s"]), fmt(p["unit_cpu_s"])),
        ("plant / unit (wall; CPU)", f"{fmt(p['ratio'])}; {fmt(p['ratio_cpu'])}", ""),
    ]


SECTION = Section(
    "plant",
    "(g) a plant of 4 units against the unit alone, native FMUs",
    measure_plant,
    rows_plant,
    (Target("4-unit plant / unit, 60 s, native <= 4", "plant4_vs_unit_ratio", lambda v: v <= 4.0),),
)
