"""Coupling step-size study (``hydrocosim steps``): the cost of co-simulation in accuracy.

Runs a scenario at several communication steps and coupling schemes, compares every run with the
monolithic reference (same physics, one ODE, DOP853 at tight tolerance) on the run's own output
grid, estimates the observed order of convergence per scheme, and times each run.

Errors are absolute maxima and RMS over the run: speed [pu], head [pu], torque [pu] and rotor
displacement max(|dx1|, |dy1|) [m]. Relative errors (``*_error_rel``) divide by the largest
per-unit value of the reference (1 + deviation in the deviation formulation), i.e. they are
relative to the quantity itself; ``*_error_rel_excursion`` divide by the peak-to-peak range of
the reference, the stricter scale for a small transient.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import ScenarioError
from .monolithic import reference_solution
from .scenario import Scenario, ScenarioLike, resolve_scenario

#: Scheme names of the study: the coupling scheme, ``+extrapolation`` for linear extrapolation.
SCHEMES: dict[str, tuple[str, str]] = {
    "jacobi": ("jacobi", "none"),
    "gauss-seidel": ("gauss-seidel", "none"),
    "jacobi+extrapolation": ("jacobi", "linear"),
    "gauss-seidel+extrapolation": ("gauss-seidel", "linear"),
}
DEFAULT_STEPS = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05)

SIGNALS = {
    "speed": "Shafting.speed",
    "head": "PenstockTurbine.head",
    "torque": "PenstockTurbine.torque",
}


@dataclass
class StepRow:
    """One run of the study."""

    scheme: str
    step: float
    """Communication step [s]."""
    speed_error_max: float
    head_error_max: float
    torque_error_max: float
    displacement_error_max: float
    """max over the run of max(|x1 - x1_ref|, |y1 - y1_ref|) [m]."""
    speed_error_rms: float
    head_error_rms: float
    torque_error_rms: float
    displacement_error_rms: float
    speed_error_rel: float
    head_error_rel: float
    speed_error_rel_excursion: float
    head_error_rel_excursion: float
    wall_s: float
    """Wall time of the co-simulation run [s]."""
    complete: bool


def parse_steps(text: str) -> list[float]:
    """``"1,2,5,10ms"`` or ``"0.001,0.01"`` or ``"1ms,0.02s"`` -> steps in s."""
    out = []
    unit_all = "ms" if text.strip().endswith("ms") else None
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if item.endswith("ms"):
            out.append(float(item[:-2]) * 1e-3)
        elif item.endswith("s"):
            out.append(float(item[:-1]))
        elif unit_all == "ms":
            out.append(float(item) * 1e-3)
        else:
            out.append(float(item))
    if not out or any(not (s > 0 and math.isfinite(s)) for s in out):
        raise ValueError(f"expected positive steps such as '1,2,5,10ms', got {text!r}")
    return sorted(out)


def observed_order(
    steps: Sequence[float], errors: Sequence[float], floor: float = 1e-13
) -> float | None:
    """Least-squares slope of log(error) against log(step), over errors above ``floor``."""
    pts = [
        (math.log(h), math.log(e))
        for h, e in zip(steps, errors, strict=True)
        if e > floor and math.isfinite(e)
    ]
    if len(pts) < 2:
        return None
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def _errors(frame: pd.DataFrame, ref: dict[str, np.ndarray], rated: float) -> dict[str, float]:
    """Errors of a run against the reference on the same times; ``rated`` is 0 (deviation) or
    1 (per-unit), to form per-unit values."""
    out: dict[str, float] = {}
    for key, col in SIGNALS.items():
        d = frame[col].to_numpy() - ref[col][: len(frame)]
        out[f"{key}_error_max"] = float(np.max(np.abs(d)))
        out[f"{key}_error_rms"] = float(np.sqrt(np.mean(d * d)))
        if key != "torque":
            per_unit = ref[col] + (1.0 - rated)
            out[f"{key}_error_rel"] = out[f"{key}_error_max"] / float(np.max(np.abs(per_unit)))
            out[f"{key}_error_rel_excursion"] = out[f"{key}_error_max"] / (
                float(np.ptp(ref[col])) or 1.0
            )
    dx = frame["Shafting.x1"].to_numpy() - ref["Shafting.x1"][: len(frame)]
    dy = frame["Shafting.y1"].to_numpy() - ref["Shafting.y1"][: len(frame)]
    dmax = np.maximum(np.abs(dx), np.abs(dy))
    out["displacement_error_max"] = float(dmax.max())
    out["displacement_error_rms"] = float(np.sqrt(np.mean(0.5 * (dx * dx + dy * dy))))
    return out


def run_study(
    scenario: ScenarioLike,
    steps: Sequence[float] = DEFAULT_STEPS,
    schemes: Sequence[str] = tuple(SCHEMES),
    end: float | None = None,
    progress: bool = False,
    overrides: Mapping[str, Any] | None = None,
) -> tuple[list[StepRow], dict[str, float | None], float]:
    """Run the study; returns the rows, the observed order of the speed error per scheme, and
    the wall time of the monolithic reference [s]. ``overrides`` (dotted fields) apply to
    every run (e.g. ``{"fmus.kind": "native"}``)."""
    from .runner import run_scenario

    name = str(scenario) if not isinstance(scenario, Scenario) else "<scenario>"
    bad = [s for s in schemes if s not in SCHEMES]
    if bad:
        raise ScenarioError(
            name,
            "--schemes",
            f"expected some of {', '.join(SCHEMES)}, got {bad[0]!r}",
        )
    from .scenario import Overrides

    base_overrides = Overrides(overrides)  # keeps where each came from
    if end is not None:
        base_overrides["scenario.end_time"] = end
    source = scenario  # each run re-reads a file, so that relative [fmus] paths still hold
    scenario, scenario_file = resolve_scenario(scenario, base_overrides)
    t0 = time.perf_counter()
    from ..phases import announce

    announce("reference", end_time=scenario.scenario.end_time)
    reference = reference_solution(scenario, name)
    reference_wall = time.perf_counter() - t0
    end_time = scenario.scenario.end_time
    rated = 1.0 if scenario.scenario.formulation == "per-unit" else 0.0
    rows: list[StepRow] = []
    for name in schemes:
        scheme, extrapolation = SCHEMES[name]
        for step in steps:
            n = round(end_time / step)
            if not math.isclose(n * step, end_time, rel_tol=1e-9):
                raise ScenarioError(
                    name,
                    "--steps",
                    f"expected steps that divide end_time {end_time} s, got {step} s",
                )
            run_overrides = {
                **(base_overrides if scenario_file is not None else {}),
                "coupling.step": step,
                "coupling.scheme": scheme,
                "coupling.extrapolation": extrapolation,
                "output.interval": step,
                "output.variables": [],
            }
            t1 = time.perf_counter()
            target = source if scenario_file is not None else scenario
            run = run_scenario(target, run_overrides, write=False, plots=False)
            wall = time.perf_counter() - t1
            frame = run.result.frame
            # compare where both exist (a standstill stop may end either a little earlier)
            frame = frame[frame["time"] <= reference.t_end + 1e-12]
            ref = reference.outputs(frame["time"].to_numpy())
            errs = _errors(frame, ref, rated)
            rows.append(
                StepRow(scheme=name, step=step, wall_s=wall, complete=run.result.complete, **errs)
            )
            if progress:
                print(
                    f"  {name:28s} {step * 1e3:7.3g} ms  speed {errs['speed_error_max']:.3e}"
                    f"  head {errs['head_error_max']:.3e}  x1 "
                    f"{errs['displacement_error_max']:.3e} m  {wall:.2f} s",
                    flush=True,
                )
    orders = {
        name: observed_order(
            [r.step for r in rows if r.scheme == name],
            [r.speed_error_max for r in rows if r.scheme == name],
        )
        for name in schemes
    }
    return rows, orders, reference_wall


def rows_frame(rows: Sequence[StepRow]) -> pd.DataFrame:
    """The study table as a DataFrame."""
    return pd.DataFrame([asdict(r) for r in rows])


def format_table(rows: Sequence[StepRow], orders: dict[str, float | None]) -> str:
    """Plain-text table of the study."""
    lines = [
        f"{'scheme':28s} {'step':>8s} {'speed err':>10s} {'(rel)':>9s} {'head err':>10s} "
        f"{'(rel)':>9s} {'torque err':>10s} {'x1/y1 err [m]':>13s} {'wall [s]':>9s}"
    ]
    for r in rows:
        lines.append(
            f"{r.scheme:28s} {r.step * 1e3:6.3g}ms {r.speed_error_max:10.3e} "
            f"{r.speed_error_rel:9.2e} {r.head_error_max:10.3e} {r.head_error_rel:9.2e} "
            f"{r.torque_error_max:10.3e} {r.displacement_error_max:13.3e} "
            f"{r.wall_s:9.2f}"
        )
    lines.append(
        "observed order of the speed error: "
        + ", ".join(f"{k} {v:.2f}" if v is not None else f"{k} n/a" for k, v in orders.items())
    )
    return "\n".join(lines)


def plot_study(rows: Sequence[StepRow], out_dir: Path, title: str = "") -> dict[str, Path]:
    """Log-log plots: error versus step (with order-1 and order-2 guide slopes, ticks at the
    steps run) and error versus wall time; ``title`` names the scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    from .plotting import save_figure

    frame = rows_frame(rows)
    files = {}
    steps = np.array(sorted(frame["step"].unique()), dtype=float)
    for xkey, xlabel, fname in (
        ("step", "communication step [ms]", "error_vs_step.png"),
        ("wall_s", "wall time [s]", "error_vs_wall.png"),
    ):
        fig, axes = plt.subplots(1, 3, figsize=(13, 4.3), constrained_layout=True)
        for ax, (col, label) in zip(
            axes,
            (
                ("speed_error_max", "speed error, max [pu]"),
                ("head_error_max", "head error, max [pu]"),
                ("displacement_error_max", "rotor displacement error, max [m]"),
            ),
            strict=True,
        ):
            for scheme, group in frame.groupby("scheme", sort=False):
                ax.loglog(group[xkey], group[col], "o-", label=scheme)
            if xkey == "step" and steps.size > 1:
                errors = frame[col].to_numpy(dtype=float)
                errors = errors[np.isfinite(errors) & (errors > 0)]
                if errors.size:  # guides through the geometric middle of the errors
                    anchor = float(np.exp(np.mean(np.log(errors))))
                    mid = float(np.exp(np.mean(np.log(steps))))
                    for order, style in ((1, ":"), (2, "-.")):
                        ax.loglog(
                            steps, anchor * (steps / mid) ** order, style, color="0.45",
                            lw=1.0, label=f"order {order} (slope {order})",
                        )  # fmt: skip
                ax.xaxis.set_major_locator(FixedLocator(steps.tolist()))
                ax.xaxis.set_minor_locator(NullLocator())
                ax.xaxis.set_minor_formatter(NullFormatter())
                ax.set_xticks(steps, [f"{1e3 * h:g}" for h in steps])
            ax.set_xlabel(xlabel)
            ax.set_ylabel(label)
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8)
        if title:
            fig.suptitle(title)
        path = out_dir / fname
        save_figure(fig, path)  # atomically
        plt.close(fig)
        files[fname] = path
    return files
