"""The 60-s load decrease (scenarios/load/decrease-5.toml) by co-simulation against the
monolithic scipy solver at equal accuracy.

Accuracy is the maximum speed error over the run against the tight DOP853 reference
(:data:`hydrocosim.unit.monolithic.REFERENCE_OPTIONS`, rtol 1e-10) on the 10-ms output grid.
The co-simulation runs as the scenario says (10 ms coupling, its scheme). The monolithic solver
is loosened, rtol from 1e-3 down a 1-3-10 ladder with atol = 1e-3·rtol and no step limit (the
solver's own choice), and the loosest rtol whose speed error is no larger than the
co-simulation's is the monolithic run "at equal accuracy".

Both are timed alike, in one warm process (imports done, FMUs built, one untimed run first),
from the scenario file to the results on the output grid as a DataFrame: the co-simulation
with ``run_scenario(write=False)`` (FMU loading, initialisation with the rated-orbit search,
stepping), the monolithic one with the system set-up (the same
orbit search), the integration and the evaluation of the outputs on the grid. The orbit caches
are cleared before every timed run, so each pays its initialisation. Best of ``repeat``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from framework import ROOT, Context, Row, Section, Target, cli_process, fmt

RTOLS = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8)
SPEED = "Shafting.speed"
X1 = "Shafting.x1"


def clear_orbit_caches() -> None:
    """Forget every rated orbit found so far (host package and FMU copies)."""
    for name, module in list(sys.modules.items()):
        if name.endswith("physics.initial_state") and hasattr(module, "_cached_orbit"):
            module._cached_orbit.cache_clear()


def cosim_run(scenario_file: Path):
    """One co-simulation run, results in memory."""
    from hydrocosim.unit.runner import run_scenario

    out = run_scenario(scenario_file, write=False, plots=False)
    if not out.result.complete:
        raise RuntimeError(f"co-simulation failed: {out.result.message}")
    return out.result.frame


def monolithic_run(scenario, scenario_file: Path, grid: np.ndarray, **options: Any):
    """One monolithic run with solver ``options``, results on ``grid`` as a DataFrame."""
    import pandas as pd

    from hydrocosim.unit.monolithic import reference_solution

    solution = reference_solution(scenario, scenario_file, **options)
    values = solution.outputs(grid)
    return pd.DataFrame({c: values[c] for c in ["time", *(n for n in values if n != "time")]})


def _timed(fn, repeat: int) -> tuple[float, Any]:
    best, result = math.inf, None
    for _ in range(repeat):
        clear_orbit_caches()
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def measure(scenario_file: Path, repeat: int = 3) -> dict[str, Any]:
    """Wall times, errors and the ratio; see the module docstring."""
    from hydrocosim.unit.monolithic import output_times, reference_solution
    from hydrocosim.unit.scenario import load_scenario

    scenario = load_scenario(scenario_file)
    grid = output_times(scenario)
    t0 = time.perf_counter()
    ref = reference_solution(scenario, scenario_file).outputs(grid)
    reference_wall = time.perf_counter() - t0
    excursion = float(np.ptp(ref[SPEED]))

    def errors(frame) -> tuple[float, float]:
        return (
            float(np.max(np.abs(frame[SPEED].to_numpy() - ref[SPEED]))),
            float(np.max(np.abs(frame[X1].to_numpy() - ref[X1]))),
        )

    cosim_run(scenario_file)  # warm-up
    cosim_wall, frame = _timed(lambda: cosim_run(scenario_file), repeat)
    cosim_err, cosim_x1 = errors(frame)

    scan = []
    chosen = None
    for rtol in RTOLS:
        opts = {"rtol": rtol, "atol": 1e-3 * rtol, "max_step": math.inf}
        wall, mframe = _timed(lambda o=opts: monolithic_run(scenario, scenario_file, grid, **o), 1)
        err, x1 = errors(mframe)
        scan.append({"rtol": rtol, "wall_s": wall, "speed_error": err, "x1_error_m": x1})
        if err <= cosim_err:
            chosen = opts
            break
    if chosen is None:
        raise RuntimeError("no monolithic tolerance reached the co-simulation's accuracy")
    mono_wall, mframe = _timed(
        lambda: monolithic_run(scenario, scenario_file, grid, **chosen), repeat
    )
    mono_err, mono_x1 = errors(mframe)
    return {
        "scenario": str(scenario_file),
        "coupling_step_s": scenario.coupling.step,
        "scheme": f"{scenario.coupling.scheme}+{scenario.coupling.extrapolation}",
        "steps": len(grid) - 1,
        "speed_excursion": excursion,
        "reference_wall_s": reference_wall,
        "cosim_wall_s": cosim_wall,
        "cosim_speed_error": cosim_err,
        "cosim_speed_error_rel": cosim_err / excursion,
        "cosim_x1_error_m": cosim_x1,
        "cosim_us_per_step": cosim_wall / (len(grid) - 1) * 1e6,
        "monolithic_rtol": chosen["rtol"],
        "monolithic_atol": chosen["atol"],
        "monolithic_wall_s": mono_wall,
        "monolithic_speed_error": mono_err,
        "monolithic_speed_error_rel": mono_err / excursion,
        "monolithic_x1_error_m": mono_x1,
        "ratio": cosim_wall / mono_wall,
        "scan": scan,
    }


# -- (b) the load step (pythonfmu FMUs) against the monolithic solver -------------------------
def measure_loadstep(ctx: Context) -> None:
    res, tmp = ctx.res, ctx.tmp
    ls = measure(ROOT / "scenarios/load/decrease-5.toml", ctx.repeats)
    res["loadstep"] = ls
    res["loadstep_vs_monolithic_ratio"] = ls["ratio"]
    scen = str(ROOT / "scenarios/load/decrease-5.toml")
    options = ("--no-plots", "--no-progress", "--out")
    res["cold_run"] = cli_process("run", scen, *options, str(tmp / "cold"))
    res["cold_monolithic"] = cli_process(
        "run", scen, "--monolithic", *options, str(tmp / "cold-mono")
    )


def rows_loadstep(res: dict[str, Any]) -> list[Row]:
    ls = res.get("loadstep")
    if not ls:
        return []
    rows: list[Row] = [
        (f"(b) {Path(ls['scenario']).name}, {ls['steps']} steps", "co-simulation", "monolithic"),
        (
            "method",
            f"{ls['scheme']}, {ls['coupling_step_s'] * 1e3:g} ms",
            f"DOP853 rtol {ls['monolithic_rtol']:g}, atol {ls['monolithic_atol']:g}",
        ),
        (
            "max speed error vs DOP853 1e-10 [pu]",
            fmt(ls["cosim_speed_error"]),
            fmt(ls["monolithic_speed_error"]),
        ),
        (
            "  relative to the speed excursion",
            fmt(ls["cosim_speed_error_rel"]),
            fmt(ls["monolithic_speed_error_rel"]),
        ),
        ("max x1 error [m]", fmt(ls["cosim_x1_error_m"]), fmt(ls["monolithic_x1_error_m"])),
        ("wall time (warm process) [s]", fmt(ls["cosim_wall_s"]), fmt(ls["monolithic_wall_s"])),
        ("co-simulation / monolithic", fmt(ls["ratio"]), ""),
        ("co-simulation per step [µs]", fmt(ls["cosim_us_per_step"]), ""),
        ("tight reference (rtol 1e-10) [s]", "", fmt(ls["reference_wall_s"])),
    ]
    cold = res.get("cold_run")
    if cold:
        rows.append(("cold process `hydrocosim run --no-plots` [s]", fmt(cold["wall_s"]), ""))
    return rows


SECTION = Section(
    "loadstep",
    "(b) load step against the monolithic solver",
    measure_loadstep,
    rows_loadstep,
    (
        Target(
            "load step faster than monolithic (ratio < 1)",
            "loadstep_vs_monolithic_ratio",
            lambda v: v < 1.0,
        ),
    ),
)
