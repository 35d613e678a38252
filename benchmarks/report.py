"""The performance table of benchmarks/README.md, made from the JSON of ``run.py``:

    python benchmarks/run.py --json bench.json
    python benchmarks/report.py bench.json          # Markdown on stdout

One row per key of the targets (value, target, met), then the master's step breakdown and the
adaptive runs at matched accuracy (section g), where the run measured them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import run
from framework import fmt


def targets_table(res: dict[str, Any]) -> list[str]:
    lines = ["| key | value | target | met |", "|---|---:|---|---|"]
    for section in run.SECTIONS:
        for t in section.targets:
            met = res.get("targets_met", {}).get(t.key)
            verdict = "n/a" if met is None else ("yes" if met else "**no**")
            lines.append(f"| `{t.key}` | {fmt(res.get(t.key))} | {t.label} | {verdict} |")
    return lines


def master_tables(res: dict[str, Any]) -> list[str]:
    m = res.get("master")
    if not m or "cases" not in m:
        return []
    b = m["breakdown"]
    lines = [
        "",
        "Step breakdown of the load step (native FMUs, fixed 10 ms, Gauss-Seidel with "
        "extrapolation; CPU µs a step, `native.step_breakdown`):",
        "",
        "| | C step loop | Python loop |",
        "|---|---:|---:|",
        f"| whole step | {fmt(b['step_us'])} | {fmt(b['python_step_us'])} |",
        f"| the FMUs' own work | {fmt(b['fmu_work_us'])} | {fmt(b['fmu_work_us'])} |",
        f"| the master | {fmt(b['master_us'])} | {fmt(b['python_master_us'])} |",
        "| FMI calls a step (set, get, doStep) | {set}, {get}, {doStep} | the same |".format(
            **b["calls_per_step"]
        ),
        "",
        "Adaptive steps at the speed error of the fixed 10-ms run (section g):",
        "",
        "| case | error estimate | fixed steps | adaptive steps | ratio | speed error "
        "fixed; adaptive [pu] |",
        "|---|---|---:|---:|---:|---|",
    ]
    for c in m["cases"].values():
        ad = c["adaptive"]
        steps = "n/a" if ad is None else str(ad["steps"])
        err = "n/a" if ad is None else fmt(ad["speed_error"])
        lines.append(
            f"| {c['scenario']} | {c['error_estimate']} | {c['fixed_steps']} | {steps} | "
            f"{fmt(c['steps_ratio'])} | {fmt(c['fixed_speed_error'])}; {err} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("json", type=Path, help="the JSON that run.py --json wrote")
    args = parser.parse_args(argv)
    res = json.loads(args.json.read_text())
    m = res.get("machine", {})
    print(
        f"{m.get('cpu')}, {m.get('cores')} cores, Python {m.get('python')}; load average "
        f"{m.get('load_average')} at the start, {m.get('load_average_end')} at the end."
    )
    print()
    print("\n".join(targets_table(res) + master_tables(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
