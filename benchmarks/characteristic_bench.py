"""(i) The characteristic turbine's native step, as a section of ``run.py``:

* ``characteristic_native_step_ratio``: the time per communication step of a whole native
  co-simulation with the characteristic turbine (scenarios/turbine/characteristic/closure/
  case-1.1.toml, the Francis table of fit5) over that of the same case with the surface
  cluster (scenarios/closure/fit5/case-1.1.toml), both to T_close = 20 s, warm process, best
  of ``repeat``, side by side in one run (target: <= 2);
* ``characteristic_turbine_step_ratio`` (no target): the same ratio for the native
  PenstockTurbine FMU stepped alone by fmpy through the same closure (inputs set, doStep,
  outputs read at every step), where the turbine is all there is to time besides fmpy's calls.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import loadstep
from framework import ROOT, Context, Row, Section, Target, fmt

SURFACE = ROOT / "scenarios" / "closure" / "fit5" / "case-1.1.toml"
CHARACTERISTIC = ROOT / "scenarios" / "turbine" / "characteristic" / "closure" / "case-1.1.toml"
END = {"fmus.kind": "native", "scenario.end_time": 20.0}


def unit_step_us(scenario: Path, repeat: int) -> tuple[float, int]:
    """(best µs per communication step, steps) of the native co-simulation to 20 s."""
    from hydrocosim.unit.runner import run_scenario

    best, steps = math.inf, 0
    for _ in range(repeat + 1):  # the first builds the FMUs and warms the process
        loadstep.clear_orbit_caches()
        t0 = time.perf_counter()
        out = run_scenario(scenario, END, write=False, plots=False)
        wall = time.perf_counter() - t0
        if not out.result.complete:
            raise RuntimeError(f"{scenario.name}: {out.result.message}")
        steps = len(out.result.frame) - 1
        best = min(best, wall / steps * 1e6) if _ else best
    return best, steps


def turbine_step_us(fmu: Path, characteristic: bool, repeat: int, steps: int = 2000) -> float:
    """Best µs per step of the PenstockTurbine FMU alone through a closure from Y = 1."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = extract(str(fmu))
    best = math.inf
    for _ in range(repeat):
        slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=folder,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="bench",
        )
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.setInteger([vr["formulation"]], [2])  # per-unit
        slave.setBoolean([vr["characteristic_turbine"]], [characteristic])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        inputs, outputs = [vr["speed"], vr["opening"]], [vr["torque"], vr["flow"], vr["head"]]
        t0 = time.perf_counter()
        for k in range(steps):
            t = 0.01 * k
            slave.setReal(inputs, [1.0 + 0.03 * t, max(1.0 - t / 25.0, 0.0)])
            slave.getReal(outputs)
            slave.doStep(t, 0.01)
        best = min(best, (time.perf_counter() - t0) / steps * 1e6)
        slave.terminate()
        slave.freeInstance()
    return best


def measure(ctx: Context) -> None:
    from hydrocosim.unit.characteristic import characteristic_fmus, characteristic_text
    from hydrocosim.unit.fmu_sets import built_fmus
    from hydrocosim.unit.scenario import load_scenario

    repeat = ctx.repeats
    surface_us, steps = unit_step_us(SURFACE, repeat)
    char_us, _ = unit_step_us(CHARACTERISTIC, repeat)
    scenario = load_scenario(CHARACTERISTIC)
    table = characteristic_text(scenario, CHARACTERISTIC)
    fmu = characteristic_fmus(table, "native")["PenstockTurbine"]
    plain = built_fmus("native")["PenstockTurbine"]
    alone = (turbine_step_us(plain, False, repeat), turbine_step_us(fmu, True, repeat))
    ctx.res["characteristic"] = {
        "scenarios": [str(SURFACE.relative_to(ROOT)), str(CHARACTERISTIC.relative_to(ROOT))],
        "steps": steps,
        "surface_us_per_step": surface_us,
        "characteristic_us_per_step": char_us,
        "turbine_alone_surface_us_per_step": alone[0],
        "turbine_alone_characteristic_us_per_step": alone[1],
    }
    ctx.res["characteristic_native_step_ratio"] = char_us / surface_us
    ctx.res["characteristic_turbine_step_ratio"] = alone[1] / alone[0]


def rows(res: dict[str, Any]) -> list[Row]:
    c = res.get("characteristic")
    if not c:
        return []
    return [
        (
            f"(i) characteristic turbine, case 1.1 to 20 s, {c['steps']} steps",
            "surface",
            "charact.",
        ),
        (
            "  native co-simulation, per step [µs]",
            fmt(c["surface_us_per_step"]),
            fmt(c["characteristic_us_per_step"]),
        ),
        (
            "  PenstockTurbine FMU alone (fmpy), per step [µs]",
            fmt(c["turbine_alone_surface_us_per_step"]),
            fmt(c["turbine_alone_characteristic_us_per_step"]),
        ),
        (
            "  characteristic / surface (co-simulation; FMU alone)",
            f"{fmt(res['characteristic_native_step_ratio'])}; "
            f"{fmt(res['characteristic_turbine_step_ratio'])}",
            "",
        ),
    ]


SECTION = Section(
    "characteristic",
    "(i) the characteristic turbine's native step",
    measure,
    rows,
    (
        Target(
            "characteristic native step / surface cluster <= 2",
            "characteristic_native_step_ratio",
            lambda v: v <= 2.0,
        ),
    ),
)
