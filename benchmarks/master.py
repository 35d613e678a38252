"""(g) The master: its step loop, error-controlled steps and a quick command line, measured side
by side in one run with the native FMUs (``benchmarks/run.py`` section ``master``).

* ``native_step_us``: one communication step of the 60-s load step (scenarios/load/
  decrease-5.toml: Gauss-Seidel with extrapolation at a fixed 10 ms), the difference of a 60-s
  and a 6-s run over their 5400 steps (loading and initialisation cancel), warm process, best
  of ``repeat``;
* ``native_adaptive_realtime_factor``: 60 s over the wall time of the same load step with
  adaptive steps at the tolerance that matches the fixed run's speed error (below; loading
  and the orbit search included; the default tolerances' figures beside it), and
  ``native_vs_monolithic_ratio``: that wall time over the monolithic DOP853 at the same speed
  accuracy (the loosest tolerance no less accurate: :func:`native.loadstep_figures`);
* the step's breakdown (:func:`native.step_breakdown`: the FMUs' own work, the master's part,
  in the C step loop and in the Python loop; CPU time);
* ``cli_help_s``: a ``hydrocosim --help`` process; ``native_run_process_s``: a whole
  ``hydrocosim run decrease-5.toml --fmus native --no-plots`` process (fixed 10 ms),
  ``native_adaptive_run_process_s`` the same with ``--step adaptive``, and
  ``monolithic_run_process_s`` the same with ``--monolithic``; each best of ``repeat``;
* ``adaptive_steps``: on the load step, closure case 1.1 and the elastic case 1.1, the
  adaptive run (the scenario's default error estimate) at the loosest tolerance of a ladder
  (the default tolerances scaled by :data:`SCALES`) whose speed error is no larger than the
  fixed 10-ms run's, against the monolithic reference
  (the elastic case: a fixed 0.5-ms run), up to 0.2 s before a standstill stop; the ratio of
  its steps to the fixed run's (target 1/3).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import loadstep
import native
import numpy as np
from framework import ROOT, Context, Row, Section, Target, cli_process, fmt

LOAD = ROOT / "scenarios/load/decrease-5.toml"
CLOSURE = ROOT / "scenarios/closure/fit5/case-1.1.toml"
ELASTIC = ROOT / "scenarios/elastic/closure/case-1.1.toml"
SCALES = (100.0, 30.0, 10.0, 3.0, 1.0, 0.3, 0.1, 0.03)
"""Factors on the error estimate's default rtol and atol tried, loosest first."""


def step_us(repeat: int) -> dict[str, float]:
    """µs per communication step of the fixed load step (wall and CPU)."""

    def timed(end: float) -> tuple[float, float]:
        best_w, best_c = np.inf, np.inf
        for _ in range(repeat):
            loadstep.clear_orbit_caches()
            w0, c0 = time.perf_counter(), time.process_time()
            native.native_run(LOAD, {"scenario.end_time": end})
            best_w = min(best_w, time.perf_counter() - w0)
            best_c = min(best_c, time.process_time() - c0)
        return best_w, best_c

    timed(6.0)  # warm-up
    (w60, c60), (w6, c6) = timed(60.0), timed(6.0)
    return {"wall_us": (w60 - w6) / 5400 * 1e6, "cpu_us": (c60 - c6) / 5400 * 1e6}


def processes(tmp: Path, repeat: int) -> dict[str, Any]:
    """Fresh ``hydrocosim`` processes: --help and whole runs of the load step.

    The package's byte code is written first, as an installation has it (an editable install
    under ``PYTHONDONTWRITEBYTECODE`` compiles every module of the package in every process).
    """
    import compileall

    import hydrocosim
    import hydrocosim.fmus

    for package in (hydrocosim, hydrocosim.fmus):
        compileall.compile_dir(Path(package.__file__).parent, quiet=1)
    out: dict[str, Any] = {}
    runs = {
        "help": ["--help"],
        "native_run": ["run", str(LOAD), "--fmus", "native"],
        "native_adaptive_run": ["run", str(LOAD), "--fmus", "native", "--step", "adaptive"],
        "monolithic_run": ["run", str(LOAD), "--monolithic"],
    }
    for name, args in runs.items():
        extra = [] if name == "help" else ["--no-plots", "--no-progress", "--force"]
        best: dict[str, Any] | None = None
        for i in range(repeat):
            target = [] if name == "help" else ["--out", str(tmp / f"{name}-{i}")]
            r = cli_process(*args, *extra, *target)
            if r["returncode"] != 0:
                raise RuntimeError(f"hydrocosim {' '.join(args)} failed: {r['tail']}")
            if best is None or r["wall_s"] < best["wall_s"]:
                best = r
        out[name] = best
    return out


def _reference(scenario_file: Path):
    """(outputs at times, last time compared) of the reference of a case."""
    from hydrocosim.unit.monolithic import reference_solution
    from hydrocosim.unit.scenario import load_scenario

    scenario = load_scenario(scenario_file)
    margin = 0.2 if scenario.scenario.stop_at_standstill else 0.0
    if scenario.fmus.waterway == "elastic":
        frame, _ = native.native_run(scenario_file, {"coupling.step": 0.0005})
        t = frame["time"].to_numpy()
        speed = frame[loadstep.SPEED].to_numpy()
        return (lambda times: np.interp(times, t, speed)), float(t[-1]) - margin
    solution = reference_solution(scenario, scenario_file)
    return (lambda times: solution.outputs(times)[loadstep.SPEED]), solution.t_end - margin


def adaptive_case(scenario_file: Path) -> dict[str, Any]:
    """The fixed run and the adaptive run at matched speed error (module docstring): the
    scenario's default error estimate, its default tolerances scaled by the loosest factor
    of :data:`SCALES` no less accurate than the fixed 10-ms run."""
    from hydrocosim.unit.scenario import load_scenario

    exact, t_end = _reference(scenario_file)

    def error(frame) -> float:
        t = frame["time"].to_numpy()
        keep = t <= t_end + 1e-12
        return float(np.max(np.abs(frame[loadstep.SPEED].to_numpy()[keep] - exact(t[keep]))))

    frame, fixed_steps = native.native_run(scenario_file)
    fixed_error = error(frame)
    control = load_scenario(scenario_file, {"coupling.step": "adaptive"}).step_control()
    assert control is not None
    scan, chosen = [], None
    for scale in SCALES:
        rtol, atol = control.rtol * scale, control.atol * scale
        over = {"coupling.step": "adaptive", "coupling.rtol": rtol, "coupling.atol": atol}
        t0 = time.perf_counter()
        frame, steps = native.native_run(scenario_file, over)
        row = {"rtol": rtol, "atol": atol, "steps": steps, "speed_error": error(frame)}
        row["wall_s"] = time.perf_counter() - t0
        scan.append(row)
        if row["speed_error"] <= fixed_error:
            chosen = row
            break
    return {
        "scenario": str(scenario_file.relative_to(ROOT)),
        "error_estimate": control.error,
        "fixed_steps": fixed_steps,
        "fixed_speed_error": fixed_error,
        "adaptive": chosen,
        "steps_ratio": chosen["steps"] / fixed_steps if chosen else None,
        "scan": scan,
    }


def measure_master(ctx: Context) -> None:
    res = ctx.res
    reps = ctx.repeats
    st = step_us(reps)
    breakdown = native.step_breakdown(LOAD, steps=300 if ctx.args.quick else 2000)
    print("(g) processes ...", file=sys.stderr)
    proc = processes(ctx.tmp, reps)
    if ctx.args.quick:  # a smoke test: no reference solves
        res["master"] = {"step": st, "breakdown": breakdown, "processes": proc}
        res["native_step_us"] = st["wall_us"]
        res["cli_help_s"] = proc["help"]["wall_s"]
        res["native_run_process_s"] = proc["native_run"]["wall_s"]
        return
    cases = {}
    for name, case in (("loadstep", LOAD), ("closure", CLOSURE), ("elastic", ELASTIC)):
        print(f"(g) adaptive steps at matched accuracy: {name} ...", file=sys.stderr)
        cases[name] = adaptive_case(case)
    matched = cases["loadstep"]["adaptive"]
    over = {"coupling.step": "adaptive"}
    if matched is not None:  # the tolerance of the same speed error as the fixed run
        over.update({"coupling.rtol": matched["rtol"], "coupling.atol": matched["atol"]})
    adaptive = native.loadstep_figures(LOAD, reps, over)
    default = native.loadstep_figures(LOAD, reps, {"coupling.step": "adaptive"})
    res["master"] = {
        "step": st,
        "breakdown": breakdown,
        "adaptive_loadstep": adaptive,
        "adaptive_loadstep_default": default,
        "processes": proc,
        "cases": cases,
    }
    res["native_step_us"] = st["wall_us"]
    res["native_adaptive_realtime_factor"] = 60.0 / adaptive["native_wall_s"]
    res["native_vs_monolithic_ratio"] = adaptive["ratio"]
    res["cli_help_s"] = proc["help"]["wall_s"]
    res["native_run_process_s"] = proc["native_run"]["wall_s"]
    res["native_adaptive_run_process_s"] = proc["native_adaptive_run"]["wall_s"]
    res["monolithic_run_process_s"] = proc["monolithic_run"]["wall_s"]
    for name in ("help", "native_run", "native_adaptive_run", "monolithic_run"):
        res[f"{'cli_help' if name == 'help' else name + '_process'}_cpu_s"] = proc[name]["cpu_s"]
    res["native_step_cpu_us"] = st["cpu_us"]
    res["native_adaptive_realtime_factor_cpu"] = 60.0 / adaptive["native_cpu_s"]
    for name, case in cases.items():
        res[f"adaptive_{name}_steps_ratio"] = case["steps_ratio"]


def rows_master(res: dict[str, Any]) -> list[Row]:
    m = res.get("master")
    if not m or "cases" not in m:  # --quick: nothing to table but the keys
        return []
    a, st, p = m["adaptive_loadstep"], m["step"], m["processes"]
    b = m["breakdown"]
    d = m["adaptive_loadstep_default"]
    rows: list[Row] = [
        ("(g) the master, native FMUs, decrease-5.toml", "value", ""),
        (
            f"  step (CPU) [µs]: FMUs' work; master ({'C' if b['step_kernel'] else 'Python'} loop)",
            fmt(b["fmu_work_us"]),
            fmt(b["master_us"]),
        ),
        (
            "    the same step in the Python loop: whole step; master",
            fmt(b["python_step_us"]),
            fmt(b["python_master_us"]),
        ),
        (
            "    FMI calls a step (set, get, doStep)",
            "{set} {get} {doStep}".format(**b["calls_per_step"]),
            "",
        ),
        (
            f"  adaptive, default tolerances: {d['steps']} steps, speed error [pu]",
            fmt(d["native_speed_error"]),
            fmt(60.0 / d["native_wall_s"]),
        ),
        (
            "  per step, fixed 10 ms GS+extrapolation [µs] (wall; CPU)",
            fmt(st["wall_us"]),
            fmt(st["cpu_us"]),
        ),
        (f"  adaptive: {a['steps']} steps, speed error [pu]", fmt(a["native_speed_error"]), ""),
        (
            "  adaptive run, warm process [s] (wall; CPU)",
            fmt(a["native_wall_s"]),
            fmt(a["native_cpu_s"]),
        ),
        (
            f"  monolithic at that accuracy (DOP853 rtol {a['monolithic_rtol']:g}) [s]",
            fmt(a["monolithic_wall_s"]),
            "",
        ),
        (
            "  adaptive / monolithic (wall; CPU)",
            fmt(a["ratio"]),
            fmt(a["ratio_cpu"]),
        ),
        (
            "  adaptive real-time factor (wall; CPU)",
            fmt(60.0 / a["native_wall_s"]),
            fmt(60.0 / a["native_cpu_s"]),
        ),
        (
            "  process `hydrocosim --help` [s] (wall; CPU)",
            fmt(p["help"]["wall_s"]),
            fmt(p["help"]["cpu_s"]),
        ),
        (
            "  process `hydrocosim run --fmus native --no-plots` [s] (wall; CPU)",
            fmt(p["native_run"]["wall_s"]),
            fmt(p["native_run"]["cpu_s"]),
        ),
        (
            "    with --step adaptive [s] (wall; CPU)",
            fmt(p["native_adaptive_run"]["wall_s"]),
            fmt(p["native_adaptive_run"]["cpu_s"]),
        ),
        (
            "    with --monolithic [s] (wall; CPU)",
            fmt(p["monolithic_run"]["wall_s"]),
            fmt(p["monolithic_run"]["cpu_s"]),
        ),
    ]
    for name, c in m["cases"].items():
        ad = c["adaptive"]
        rows.append(
            (
                f"  {name}: steps adaptive / fixed at matched speed error ({c['error_estimate']})",
                fmt(c["steps_ratio"]),
                "none" if ad is None else f"{ad['steps']}/{c['fixed_steps']}",
            )
        )
        if ad is not None:
            rows.append(
                (
                    f"    rtol {ad['rtol']:g}: speed error adaptive; fixed 10 ms [pu]",
                    fmt(ad["speed_error"]),
                    fmt(c["fixed_speed_error"]),
                )
            )
    return rows


SECTION = Section(
    "master",
    "(g) the master: step loop, adaptive steps, command line",
    measure_master,
    rows_master,
    (
        Target("native step (fixed 10 ms) <= 20 µs", "native_step_us", lambda v: v <= 20.0),
        Target(
            "native adaptive real-time factor >= 1000",
            "native_adaptive_realtime_factor",
            lambda v: v >= 1000.0,
        ),
        Target(
            "native adaptive / monolithic <= 0.2", "native_vs_monolithic_ratio", lambda v: v <= 0.2
        ),
        Target("hydrocosim --help <= 0.3 s", "cli_help_s", lambda v: v <= 0.3),
        Target("hydrocosim run process <= 1.5 s", "native_run_process_s", lambda v: v <= 1.5),
        Target(
            "adaptive load step <= 1/3 of the steps",
            "adaptive_loadstep_steps_ratio",
            lambda v: v <= 1 / 3,
        ),
        Target(
            "adaptive closure 1.1 <= 1/3 of the steps",
            "adaptive_closure_steps_ratio",
            lambda v: v <= 1 / 3,
        ),
        Target(
            "adaptive elastic 1.1 <= 1/3 of the steps",
            "adaptive_elastic_steps_ratio",
            lambda v: v <= 1 / 3,
        ),
    ),
)
