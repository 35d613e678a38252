"""The native FMUs, for ``benchmarks/run.py`` (e):

* ``native_loadstep_s``: the 60-s load step (scenarios/load/decrease-5.toml: Gauss-Seidel with
  extrapolation at 10 ms) with ``[fmus] kind = "native"``, warm process, best of ``repeat``,
  from the scenario file to the results in memory (loading, initialisation with the orbit
  search, stepping), timed as :mod:`loadstep` times the pythonfmu run;
* ``native_vs_monolithic_ratio``: that over the monolithic scipy solver at equal accuracy (the
  loosest DOP853 tolerance whose speed error is no larger than the native run's), both timed
  here, side by side;
* ``native_realtime_factor``: simulated time over ``native_loadstep_s``;
* ``native_libcosim_ratio``: libcosim's time per communication step over ours, on the same SSP
  package of native FMUs (the load step with a constant load, so that no pythonfmu LoadSchedule
  enters), both with fixed-step Jacobi and the time per step taken between a short and the full
  run (loading and initialisation excluded). libcosim runs in its own process
  (``benchmarks/native_libcosim.py``);
* ``native_elastic_closure_s``: the elastic waterway's case 1.1 (scenarios/elastic/closure:
  the native ElasticPenstockTurbine, N_p = 25, to standstill at 23.2 s) with the native FMUs,
  beside ``pythonfmu_elastic_closure_s``, the same with the pythonfmu FMUs, both timed as the
  load step (warm process, best of ``repeat``).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import loadstep
import numpy as np

HERE = Path(__file__).resolve().parent
NATIVE = {"fmus.kind": "native"}


def _timed(fn, repeat: int) -> tuple[float, float, Any]:
    """(best wall time, best CPU time of this process [s], result) of ``repeat`` calls. On a
    shared machine the CPU time is the steadier figure: it does not count the time the
    process waits for a core."""
    wall, cpu, result = math.inf, math.inf, None
    for _ in range(repeat):
        loadstep.clear_orbit_caches()
        t0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu, result


def native_run(scenario_file: Path, overrides: dict[str, Any] | None = None):
    """One co-simulation run with the native FMUs, results in memory (the frame, and the
    accepted steps)."""
    from hydrocosim.unit.runner import run_scenario

    out = run_scenario(scenario_file, {**NATIVE, **(overrides or {})}, write=False, plots=False)
    if not out.result.complete:
        raise RuntimeError(f"native co-simulation failed: {out.result.message}")
    return out.result.frame, out.result.steps_done


def loadstep_figures(
    scenario_file: Path, repeat: int = 3, overrides: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Native load step (with ``overrides``, e.g. adaptive steps), its error, and the
    monolithic solver at the same accuracy."""
    from hydrocosim.fmus.native import ensure_native_fmus
    from hydrocosim.unit.monolithic import output_times, reference_solution
    from hydrocosim.unit.scenario import load_scenario

    ensure_native_fmus()  # built before anything is timed
    scenario = load_scenario(scenario_file, overrides)
    grid = output_times(scenario)
    solution = reference_solution(scenario, scenario_file)

    def speed_error(frame) -> float:
        exact = solution.outputs(frame["time"].to_numpy())[loadstep.SPEED]  # any time grid
        return float(np.max(np.abs(frame[loadstep.SPEED].to_numpy() - exact)))

    native_run(scenario_file, overrides)  # warm-up
    wall, cpu, (frame, steps) = _timed(lambda: native_run(scenario_file, overrides), repeat)
    error = speed_error(frame)
    chosen, scan = None, []
    for rtol in loadstep.RTOLS:
        opts = {"rtol": rtol, "atol": 1e-3 * rtol, "max_step": math.inf}
        mono = loadstep._timed(
            lambda o=opts: loadstep.monolithic_run(scenario, scenario_file, grid, **o), 1
        )[1]
        scan.append({"rtol": rtol, "speed_error": speed_error(mono)})
        if speed_error(mono) <= error:
            chosen = opts
            break
    if chosen is None:
        raise RuntimeError("no monolithic tolerance reached the native run's accuracy")
    mono_wall, mono_cpu, mono = _timed(
        lambda: loadstep.monolithic_run(scenario, scenario_file, grid, **chosen), repeat
    )
    return {
        "scenario": str(scenario_file),
        "scheme": f"{scenario.coupling.scheme}+{scenario.coupling.extrapolation}",
        "coupling_step_s": scenario.coupling.step,
        "steps": steps,
        "native_wall_s": wall,
        "native_cpu_s": cpu,
        "native_us_per_step": wall / steps * 1e6,
        "native_speed_error": error,
        "monolithic_rtol": chosen["rtol"],
        "monolithic_wall_s": mono_wall,
        "monolithic_cpu_s": mono_cpu,
        "monolithic_speed_error": speed_error(mono),
        "ratio": wall / mono_wall,
        "ratio_cpu": cpu / mono_cpu,
        "realtime_factor": scenario.scenario.end_time / wall,
        "realtime_factor_cpu": scenario.scenario.end_time / cpu,
        "scan": scan,
    }


def _ours_jacobi_wall(ssp: Path, stop: float) -> float:
    """Wall time of our master running the package to ``stop`` with plain Jacobi."""
    from hydrocosim.cosim.algorithms import JacobiAlgorithm
    from hydrocosim.interop.run import ssp_execution
    from hydrocosim.interop.ssp import extract_fmus, read_ssp, ssp_temp_dir

    system = read_ssp(ssp)
    with ssp_temp_dir() as tmp:
        files = extract_fmus(ssp, tmp)
        t0 = time.perf_counter()
        execution = ssp_execution(system, files, JacobiAlgorithm(system.order()), stop=stop)
        result = execution.run()
        wall = time.perf_counter() - t0
    if not result.complete:
        raise RuntimeError(f"our run of {ssp.name} failed: {result.message}")
    return wall


def libcosim_figures(scenario_file: Path, repeat: int = 3, short: float = 6.0) -> dict[str, Any]:
    """libcosim per step over ours on the native FMUs (see the module docstring)."""
    from hydrocosim.interop.ssp import export_ssp

    with tempfile.TemporaryDirectory(prefix="hydrocosim_native_ssp_") as tmp:
        ssp = Path(tmp) / "native.ssp"
        export_ssp(scenario_file, ssp, {**NATIVE, "load.changes": []})
        from hydrocosim.interop.ssp import read_ssp

        system = read_ssp(ssp)
        stop, step = float(system.stop), float(system.step)
        n_long, n_short = round(stop / step), round(short / step)
        _ours_jacobi_wall(ssp, short)  # warm-up
        long_wall = min(_ours_jacobi_wall(ssp, stop) for _ in range(repeat))
        short_wall = min(_ours_jacobi_wall(ssp, short) for _ in range(repeat))
        ours = (long_wall - short_wall) / (n_long - n_short)
        proc = subprocess.run(
            [sys.executable, str(HERE / "native_libcosim.py"), str(ssp), str(n_long), str(repeat)],
            capture_output=True,
            text=True,
            timeout=600,
            check=False,
        )
    if proc.returncode != 0:
        reason = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"ours_us_per_step": ours * 1e6, "libcosim_us_per_step": None, "note": reason}
    lib = json.loads(proc.stdout.strip().splitlines()[-1])
    return {
        "steps": n_long,
        "ours_us_per_step": ours * 1e6,
        "ours_full_run_s": long_wall,
        "libcosim_us_per_step": lib["us_per_step"],
        "libcosim_full_run_s": lib["full_run_s"],
        "ratio": lib["us_per_step"] / (ours * 1e6),
        "note": None,
    }


def elastic_figures(scenario_file: Path, repeat: int = 3) -> dict[str, Any]:
    """The elastic closure case with native and with pythonfmu FMUs (module docstring)."""
    from hydrocosim.fmus.build import ensure_fmus
    from hydrocosim.fmus.native import ensure_native_fmus
    from hydrocosim.unit.runner import run_scenario

    ensure_native_fmus()
    ensure_fmus()
    out: dict[str, Any] = {"scenario": str(scenario_file)}
    for kind in ("native", "pythonfmu"):

        def run(kind: str = kind):
            done = run_scenario(scenario_file, {"fmus.kind": kind}, write=False, plots=False)
            if not done.result.complete:
                raise RuntimeError(f"{kind} elastic run failed: {done.result.message}")
            return done.result.frame

        run()  # warm-up
        wall, cpu, frame = _timed(run, repeat)
        out[f"{kind}_wall_s"], out[f"{kind}_cpu_s"] = wall, cpu
        out["steps"] = len(frame) - 1
    out["native_us_per_step"] = out["native_wall_s"] / out["steps"] * 1e6
    out["pythonfmu_us_per_step"] = out["pythonfmu_wall_s"] / out["steps"] * 1e6
    out["speedup"] = out["pythonfmu_wall_s"] / out["native_wall_s"]
    return out


def step_breakdown(scenario_file: Path, steps: int = 2000, warm: int = 500) -> dict[str, Any]:
    """Where a communication step's time goes (the fixed load step, native FMUs).

    The FMI calls of one step are recorded and replayed in a bare loop from Python; less the
    cost of as many empty calls (``fmi2GetReal`` of no value: a ctypes call's own cost), they
    are the FMUs' own work (``fmu_work_us``: doStep and the outputs computed in getReal).
    ``step_us`` is the master's whole step (in its C step loop where it runs,
    ``step_kernel``; ``python_step_us`` the same step in the Python loop), ``master_us`` the
    master's part of it (step less the FMUs' work). Call counts per step by kind. CPU time of
    this process (on a shared machine the steadier figure: it leaves out the time the process
    waits for a core)."""
    import ctypes

    from hydrocosim.fmus.native import ensure_native_fmus
    from hydrocosim.unit.fmu_sets import resolve_fmu_paths
    from hydrocosim.unit.runner import build_execution
    from hydrocosim.unit.scenario import load_scenario

    ensure_native_fmus()
    scenario = load_scenario(scenario_file, NATIVE)
    ex = build_execution(scenario, scenario_file, resolve_fmu_paths(scenario, scenario_file))
    ex._bind()
    sims = list(ex.simulators.values())
    alg = ex.algorithm
    h = ex.step
    k = [0]

    def step() -> None:
        t = ex.start + k[0] * h
        alg.transfer(t)
        for obs in ex.observers:
            obs.observe(k[0], t)
        alg.do_step(k[0], t)
        k[0] += 1

    def timed(n: int) -> float:
        t0 = time.process_time()
        for _ in range(n):
            step()
        return (time.process_time() - t0) / n * 1e6

    try:
        for sim in sims:
            sim.setup(ex.start, ex.stop, ex.parameters.get(sim.name, {}))
        alg.initialize(ex.start)
        for sim in sims:
            sim.exit_initialization()
        for _ in range(warm):
            step()
        kernel = alg._kernel is not None
        step_us = timed(steps)
        alg._kernel, alg._kernel_tried = None, True  # the Python loop from here on
        python_step_us = timed(steps)
        # record the FMI calls of one step (the C loop makes the same ones)
        calls: list[tuple[Any, tuple, str]] = []
        originals = {}
        for sim in sims:
            originals[sim.name] = sim._fast

            def wrap(fn, kind):
                def recorded(*args):
                    calls.append((fn, args, kind))
                    return fn(*args)

                return recorded

            sim._fast = tuple(
                wrap(f, kind) if f is not None else None
                for f, kind in zip(sim._fast, ("get", "set", "doStep"), strict=True)
            )
        step()
        for sim in sims:
            sim._fast = originals[sim.name]
        replay = [(fn, args) for fn, args, _ in calls]
        t0 = time.process_time()
        for _ in range(steps):
            for fn, args in replay:
                fn(*args)
        calls_us = (time.process_time() - t0) / steps * 1e6
        get, args = next((fn, a) for fn, a, kind in calls if kind == "get")
        empty = (args[0], args[1], ctypes.c_size_t(0), args[3])
        t0 = time.process_time()
        for _ in range(steps * len(replay)):
            get(*empty)
        empty_us = (time.process_time() - t0) / (steps * len(replay)) * 1e6
    finally:
        for sim in sims:
            sim.close()
    counts = {kind: sum(1 for *_, c in calls if c == kind) for kind in ("set", "get", "doStep")}
    fmu_work = max(calls_us - len(replay) * empty_us, 0.0)
    return {
        "scenario": str(scenario_file),
        "step_kernel": kernel,
        "step_us": step_us,
        "python_step_us": python_step_us,
        "fmu_work_us": fmu_work,
        "fmi_calls_from_python_us": calls_us,
        "empty_call_us": empty_us,
        "master_us": step_us - fmu_work,
        "python_master_us": python_step_us - fmu_work,
        "calls_per_step": counts,
    }
