"""(f) The native FMUs, as a section of ``run.py``: the load step against the monolithic solver,
libcosim on the same FMUs, the elastic closure case (the figures: :mod:`native`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import native
from framework import ROOT, Context, Row, Section, Target, fmt


# -- (f) the native FMUs ------------------------------------------------------------------------
def measure_native(ctx: Context) -> None:
    res, args = ctx.res, ctx.args
    scen = ROOT / "scenarios/load/decrease-5.toml"
    nat = {"loadstep": native.loadstep_figures(scen, ctx.repeats)}
    if args.no_libcosim:
        nat["libcosim"] = {
            "ours_us_per_step": None,
            "libcosim_us_per_step": None,
            "note": "not measured (--no-libcosim)",
        }
    else:
        nat["libcosim"] = native.libcosim_figures(scen, ctx.repeats)
    res["native"] = nat
    res["native_loadstep_s"] = nat["loadstep"]["native_wall_s"]
    res["native_vs_monolithic_ratio"] = nat["loadstep"]["ratio"]
    res["native_realtime_factor"] = nat["loadstep"]["realtime_factor"]
    res["native_libcosim_ratio"] = nat["libcosim"].get("ratio")
    elastic = ROOT / "scenarios/elastic/closure/case-1.1.toml"
    nat["elastic"] = native.elastic_figures(elastic, ctx.repeats)
    res["native_elastic_closure_s"] = nat["elastic"]["native_wall_s"]
    res["pythonfmu_elastic_closure_s"] = nat["elastic"]["pythonfmu_wall_s"]


def rows_native(res: dict[str, Any]) -> list[Row]:
    nat = res.get("native")
    if not nat:
        return []
    n = nat["loadstep"]
    rows: list[Row] = [
        (
            f"(f) native FMUs, {Path(n['scenario']).name}, {n['steps']} steps",
            "native",
            "monolithic",
        ),
        (
            "method",
            f"{n['scheme']}, {n['coupling_step_s'] * 1e3:g} ms",
            f"DOP853 rtol {n['monolithic_rtol']:g}",
        ),
        ("max speed error [pu]", fmt(n["native_speed_error"]), fmt(n["monolithic_speed_error"])),
        ("wall time (warm process) [s]", fmt(n["native_wall_s"]), fmt(n["monolithic_wall_s"])),
        ("CPU time of the process [s]", fmt(n["native_cpu_s"]), fmt(n["monolithic_cpu_s"])),
        ("native / monolithic (wall; CPU)", f"{fmt(n['ratio'])}; {fmt(n['ratio_cpu'])}", ""),
        ("native per step [µs]", fmt(n["native_us_per_step"]), ""),
        (
            "real-time factor (simulated / wall; / CPU)",
            f"{fmt(n['realtime_factor'])}; {fmt(n['realtime_factor_cpu'])}",
            "",
        ),
    ]
    lc = nat["libcosim"]
    rows.append(("same native FMUs, Jacobi, µs per step", "ours", "libcosimpy"))
    rows.append(
        (
            "  (loading and initialisation excluded)",
            fmt(lc["ours_us_per_step"]),
            fmt(lc["libcosim_us_per_step"]),
        )
    )
    if lc.get("note"):
        rows.append(("  libcosim", lc["note"], ""))
    el = nat.get("elastic")
    if el:
        rows.append(
            (f"elastic {Path(el['scenario']).name}, {el['steps']} steps", "native", "pythonfmu")
        )
        rows.append(
            (
                "  wall time (warm process) [s]",
                fmt(el["native_wall_s"]),
                fmt(el["pythonfmu_wall_s"]),
            )
        )
        rows.append(
            ("  per step [µs]", fmt(el["native_us_per_step"]), fmt(el["pythonfmu_us_per_step"]))
        )
    return rows


SECTION = Section(
    "native",
    "(f) native FMUs",
    measure_native,
    rows_native,
    (
        Target(
            "native load step / monolithic <= 0.2",
            "native_vs_monolithic_ratio",
            lambda v: v <= 0.2,
        ),
        Target("native real-time factor >= 1000", "native_realtime_factor", lambda v: v >= 1000.0),
        Target(
            "libcosim per step / ours (native FMUs) >= 1",
            "native_libcosim_ratio",
            lambda v: v >= 1.0,
        ),
    ),
)
