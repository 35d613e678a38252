"""(h) A plant of four units, as a section of ``run.py``: the 60-s load step on one unit of
``scenarios/plant/4-unit/load-step.toml`` (13 native FMUs: four units and the Waterway) against
the unit alone, the 60-s load step ``scenarios/load/decrease-10.toml`` (3 native FMUs), and
against the same plant file with its first unit only (4 FMUs), all at 10 ms with Gauss-Seidel
and extrapolation, timed in this process (warm, best of the repeats, loading and
initialisation included). Keys ``plant4_vs_unit_ratio`` (plant / unit alone) and
``plant4_vs_plant1_ratio`` (plant / one-unit plant), wall time (CPU time beside it, the
steadier figure on a shared machine)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from framework import ROOT, Context, Row, Section, Target, fmt, ratio
from native import NATIVE, _timed

PLANT = ROOT / "scenarios/plant/4-unit/load-step.toml"
UNIT = ROOT / "scenarios/load/decrease-10.toml"


def one_unit_plant(folder: Path) -> Path:
    """The 4-unit plant file with its first unit only (its waterway then unscaled)."""
    text = PLANT.read_text()
    head, *units = text.split("\n[[units]]\n")
    path = folder / "load-step-1.toml"
    path.write_text(head + "\n[[units]]\n" + units[0])
    return path


def native_run(scenario_file: Path, end: float | None = None):
    """One co-simulation run with the native FMUs (until ``end`` [s]), results in memory."""
    from hydrocosim.unit.runner import run_scenario

    overrides = dict(NATIVE) | ({} if end is None else {"scenario.end_time": end})
    out = run_scenario(scenario_file, overrides, write=False, plots=False)
    if not out.result.complete:
        raise RuntimeError(f"native co-simulation failed: {out.result.message}")
    return out.result.frame


def plant_figures(folder: Path, repeat: int = 3, end: float | None = None) -> dict[str, Any]:
    """Wall and CPU time of the 4-unit plant, of the unit alone and of the one-unit plant
    (until ``end`` [s]; default the files' 60 s), and the ratios."""
    single = one_unit_plant(folder)
    native_run(PLANT, 1.0)  # the native FMUs built and loaded once before anything is timed
    plant_wall, plant_cpu, frame = _timed(lambda: native_run(PLANT, end), repeat)
    unit_wall, unit_cpu, _ = _timed(lambda: native_run(UNIT, end), repeat)
    one_wall, one_cpu, _ = _timed(lambda: native_run(single, end), repeat)
    return {
        "plant": str(PLANT.relative_to(ROOT)),
        "unit": str(UNIT.relative_to(ROOT)),
        "steps": len(frame) - 1,
        "blocks": 13,
        "plant_wall_s": plant_wall,
        "unit_wall_s": unit_wall,
        "plant1_wall_s": one_wall,
        "plant_cpu_s": plant_cpu,
        "unit_cpu_s": unit_cpu,
        "plant1_cpu_s": one_cpu,
        "ratio": ratio(plant_wall, unit_wall),
        "ratio_cpu": ratio(plant_cpu, unit_cpu),
        "ratio_plant1": ratio(plant_wall, one_wall),
        "ratio_plant1_cpu": ratio(plant_cpu, one_cpu),
    }


def measure_plant(ctx: Context) -> None:
    res = ctx.res
    res["plant"] = plant_figures(ctx.tmp, ctx.repeats, 6.0 if ctx.args.quick else None)
    res["plant4_vs_unit_ratio"] = res["plant"]["ratio"]
    res["plant4_vs_plant1_ratio"] = res["plant"]["ratio_plant1"]


def rows_plant(res: dict[str, Any]) -> list[Row]:
    p = res.get("plant")
    if not p:
        return []
    return [
        (f"(h) plant of 4 units, {Path(p['plant']).name}, {p['steps']} steps", "plant", "unit"),
        ("native FMUs", f"{p['blocks']}", "3"),
        ("wall time (warm process) [s]", fmt(p["plant_wall_s"]), fmt(p["unit_wall_s"])),
        ("CPU time of the process [s]", fmt(p["plant_cpu_s"]), fmt(p["unit_cpu_s"])),
        ("plant / unit (wall; CPU)", f"{fmt(p['ratio'])}; {fmt(p['ratio_cpu'])}", ""),
        ("one-unit plant, 4 FMUs: wall; CPU [s]", fmt(p["plant1_wall_s"]), fmt(p["plant1_cpu_s"])),
        (
            "plant / one-unit plant (wall; CPU)",
            f"{fmt(p['ratio_plant1'])}; {fmt(p['ratio_plant1_cpu'])}",
            "",
        ),
    ]


SECTION = Section(
    "plant",
    "(h) a plant of 4 units against the unit alone, native FMUs",
    measure_plant,
    rows_plant,
    (Target("4-unit plant / unit, 60 s, native <= 4", "plant4_vs_unit_ratio", lambda v: v <= 4.0),),
)
