"""The accuracy table of docs/coupling.md: bundled cases with the fixed 10-ms step (the
scenario's own step) against ``--step adaptive`` with its defaults, native FMUs, errors (maximum
over the run) against the monolithic reference, or, for the elastic waterway, against a fixed
0.5-ms run; cases that stop at standstill compared up to 0.2 s before it.

Run from the repository root: ``python docs/coupling_table.py [CASE.toml ...]`` (a few minutes
on two cores; without arguments the cases of the table). ``--both`` adds, for a closure law,
the adaptive run with the other error estimate.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hydrocosim.unit.monolithic import reference_solution
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.scenario import load_scenario

CASES = (
    "scenarios/load/decrease-5.toml",
    "scenarios/load/decrease-10.toml",
    "scenarios/load/increase-7.5.toml",
    "scenarios/load/steady.toml",
    "scenarios/verification/rejection-20.toml",
    "scenarios/closure/fit5/case-1.1.toml",
    "scenarios/closure/fit5/case-2.3.toml",
    "scenarios/closure/table1/case-4.2.toml",
    "scenarios/elastic/load/decrease-5.toml",
    "scenarios/elastic/closure/case-1.1.toml",
)
SIGNALS = (("speed", "Shafting.speed"), ("head", "PenstockTurbine.head"), ("x1", "Shafting.x1"))
NATIVE = {"fmus.kind": "native"}


def reference(case: str):
    """(outputs at given times, last time compared) of a case's reference."""
    scenario = load_scenario(case)
    margin = 0.2 if scenario.scenario.stop_at_standstill else 0.0
    if scenario.fmus.waterway == "elastic":
        fine = run_scenario(case, {**NATIVE, "coupling.step": 0.0005}, write=False, plots=False)
        t = fine.frame["time"].to_numpy()

        def outputs(times):
            return {c: np.interp(times, t, fine.frame[c].to_numpy()) for _, c in SIGNALS}

        return outputs, float(t[-1]) - margin
    solution = reference_solution(scenario, case)
    return solution.outputs, solution.t_end - margin


def errors(frame, outputs, t_end: float) -> dict[str, float]:
    t = frame["time"].to_numpy()
    keep = t <= t_end + 1e-12
    exact = outputs(t[keep])
    return {k: float(np.max(np.abs(frame[c].to_numpy()[keep] - exact[c]))) for k, c in SIGNALS}


def rows(case: str, both: bool) -> list[tuple[str, int, dict[str, float]]]:
    outputs, t_end = reference(case)
    scenario = load_scenario(case, {"coupling.step": "adaptive"})
    control = scenario.step_control()
    assert control is not None
    runs = [("fixed", {}), (f"adaptive, {control.error} (defaults)", {"coupling.step": "adaptive"})]
    if both and scenario.is_closure_law:
        other = "inputs" if control.error == "doubling" else "doubling"
        runs.append((f"adaptive, {other}", {"coupling.step": "adaptive", "coupling.error": other}))
    out = []
    for label, over in runs:
        run = run_scenario(case, {**NATIVE, **over}, write=False, plots=False)
        if label == "fixed":
            label = f"fixed {load_scenario(case).coupling.step * 1e3:g} ms"
        out.append((label, run.result.steps_done, errors(run.frame, outputs, t_end)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("cases", nargs="*", default=list(CASES))
    parser.add_argument("--both", action="store_true", help="both error estimates in law mode")
    args = parser.parse_args()
    print("| case | run | steps | speed error [pu] | head error [pu] | x1 error [m] |")
    print("|---|---|---:|---:|---:|---:|")
    for case in args.cases:
        name = str(Path(case).relative_to("scenarios").with_suffix(""))
        for i, (label, steps, e) in enumerate(rows(case, args.both)):
            first = name if i == 0 else ""
            print(
                f"| {first} | {label} | {steps} | {e['speed']:.2e} | {e['head']:.2e} "
                f"| {e['x1']:.2e} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
