"""Coupling step-size study (``hydrocosim steps``): the cost of co-simulation in accuracy.

Runs a scenario at several communication steps and coupling schemes, and with error-controlled
steps at several tolerances (``rtols``: adaptive rows, for the schemes with extrapolation),
compares every run with the monolithic reference (same physics, one ODE, DOP853 at tight
tolerance) on the run's own output grid, estimates the observed order of convergence per scheme
(fixed steps), and times each run.

Errors are absolute maxima and RMS over the run: speed [pu], head [pu], torque [pu] and rotor
displacement max(|dx1|, |dy1|) [m]; for a plant the largest over its units, and the surge-tank
level [m]. Relative errors (``*_error_rel``) divide by the largest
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
DEFAULT_RTOLS = (1e-2, 1e-3, 1e-4)
"""Relative tolerances of the adaptive rows of ``hydrocosim steps``."""

SIGNALS = {
    "speed": "Shafting.speed",
    "head": "PenstockTurbine.head",
    "torque": "PenstockTurbine.torque",
}
TANK_LEVEL = "Waterway.tank_level"
"""A plant's surge-tank level [m], compared too."""


@dataclass
class StepRow:
    """One run of the study."""

    scheme: str
    step: float
    """Communication step [s] (NaN for an adaptive row)."""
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
    steps: int = 0
    """Communication steps done (accepted)."""
    rejected: int = 0
    """Steps repeated with a shorter step (adaptive rows)."""
    rtol: float | None = None
    """Relative tolerance of an adaptive row (``None`` for a fixed step)."""
    mean_step: float = math.nan
    """The run's duration over its steps [s] (the step itself for a fixed step)."""

    @property
    def adaptive(self) -> bool:
        """True for a row with error-controlled steps."""
        return self.rtol is not None

    tank_level_error_max: float | None = None
    """A plant's surge-tank level error [m] (None for a unit)."""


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


def _errors(
    frame: pd.DataFrame, ref: dict[str, np.ndarray], rated: float, prefixes: Sequence[str] = ("",)
) -> dict[str, float]:
    """Errors of a run against the reference on the same times; ``rated`` is 0 (deviation) or
    1 (per-unit), to form per-unit values. ``prefixes`` name the units (``unit1.`` ...: the
    largest error over a plant's units)."""
    out: dict[str, float] = {}
    n = len(frame)
    for key, signal in SIGNALS.items():
        cols = [f"{p}{signal}" for p in prefixes]
        d = np.array([frame[c].to_numpy() - ref[c][:n] for c in cols])
        out[f"{key}_error_max"] = float(np.max(np.abs(d)))
        out[f"{key}_error_rms"] = float(np.sqrt(np.max(np.mean(d * d, axis=1))))
        if key != "torque":
            per_unit = max(float(np.max(np.abs(ref[c] + (1.0 - rated)))) for c in cols)
            excursion = max(float(np.ptp(ref[c])) for c in cols)
            out[f"{key}_error_rel"] = out[f"{key}_error_max"] / per_unit
            out[f"{key}_error_rel_excursion"] = out[f"{key}_error_max"] / (excursion or 1.0)
    dmax = np.zeros(0)
    for p in prefixes:
        dx = frame[f"{p}Shafting.x1"].to_numpy() - ref[f"{p}Shafting.x1"][:n]
        dy = frame[f"{p}Shafting.y1"].to_numpy() - ref[f"{p}Shafting.y1"][:n]
        rms = float(np.sqrt(np.mean(0.5 * (dx * dx + dy * dy))))
        out["displacement_error_rms"] = max(out.get("displacement_error_rms", 0.0), rms)
        dmax = np.concatenate([dmax, np.maximum(np.abs(dx), np.abs(dy))])
    out["displacement_error_max"] = float(dmax.max())
    if TANK_LEVEL in frame.columns and TANK_LEVEL in ref:
        out["tank_level_error_max"] = float(
            np.max(np.abs(frame[TANK_LEVEL].to_numpy() - ref[TANK_LEVEL][:n]))
        )
    return out


def _prefixes(scenario: Scenario) -> list[str]:
    """The units' column prefixes: ``[""]`` for a unit, ``["unit1.", ...]`` for a plant."""
    from .plant_scenario import PlantScenario

    if isinstance(scenario, PlantScenario):
        return [f"{n}." for n in scenario.unit_names]
    return [""]


def run_study(
    scenario: ScenarioLike,
    steps: Sequence[float] = DEFAULT_STEPS,
    schemes: Sequence[str] = tuple(SCHEMES),
    end: float | None = None,
    progress: bool = False,
    overrides: Mapping[str, Any] | None = None,
    rtols: Sequence[float] = (),
) -> tuple[list[StepRow], dict[str, float | None], float]:
    """Run the study; returns the rows, the observed order of the speed error per scheme (fixed
    steps), and the wall time of the monolithic reference [s]. ``overrides`` (dotted fields)
    apply to every run (e.g. ``{"fmus.kind": "native"}``); ``rtols`` add a row with adaptive
    steps per tolerance for each scheme with extrapolation."""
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
    reference = reference_solution(scenario, name)
    reference_wall = time.perf_counter() - t0
    end_time = scenario.scenario.end_time
    rated = 1.0 if scenario.scenario.formulation == "per-unit" else 0.0
    rows: list[StepRow] = []

    def one_run(label: str, run_overrides: dict[str, Any], step: float, rtol: float | None):
        t1 = time.perf_counter()
        target = source if scenario_file is not None else scenario
        given = {**(base_overrides if scenario_file is not None else {}), **run_overrides}
        # the study looks at every step asked for, the ones past the guards too
        run = run_scenario(target, given, write=False, plots=False, force=True)
        wall = time.perf_counter() - t1
        frame = run.result.frame
        # compare where both exist (a standstill stop may end either a little earlier)
        frame = frame[frame["time"] <= reference.t_end + 1e-12]
        errs = _errors(
            frame, reference.outputs(frame["time"].to_numpy()), rated, _prefixes(scenario)
        )
        row = StepRow(
            scheme=label,
            step=step,
            wall_s=wall,
            complete=run.result.complete,
            steps=run.result.steps_done,
            rejected=run.result.steps_rejected,
            rtol=rtol,
            mean_step=(
                float(frame["time"].iloc[-1]) / run.result.steps_done
                if len(frame) and run.result.steps_done
                else math.nan
            ),
            **errs,
        )
        rows.append(row)
        if progress:
            what = f"rtol {rtol:.0e}" if rtol is not None else f"{step * 1e3:7.3g} ms"
            print(
                f"  {label:28s} {what:>10s}  speed {errs['speed_error_max']:.3e}"
                f"  head {errs['head_error_max']:.3e}  x1 "
                f"{errs['displacement_error_max']:.3e} m  {row.steps} steps  {wall:.2f} s",
                flush=True,
            )

    for label in schemes:
        scheme, extrapolation = SCHEMES[label]
        coupling = {"coupling.scheme": scheme, "coupling.extrapolation": extrapolation}
        for step in steps:
            n = round(end_time / step)
            if not math.isclose(n * step, end_time, rel_tol=1e-9):
                raise ScenarioError(
                    label,
                    "--steps",
                    f"expected steps that divide end_time {end_time} s, got {step} s",
                )
            fixed = {"coupling.step": step, "output.interval": step, "output.variables": []}
            one_run(label, {**fixed, **coupling}, step, None)
        if extrapolation == "linear":
            for rtol in rtols:
                adaptive = {
                    "coupling.step": "adaptive",
                    "coupling.rtol": float(rtol),
                    "output.interval": None,
                    "output.variables": [],
                }
                one_run(label, {**adaptive, **coupling}, math.nan, float(rtol))
    orders = {
        name: observed_order(
            [r.step for r in rows if r.scheme == name and not r.adaptive],
            [r.speed_error_max for r in rows if r.scheme == name and not r.adaptive],
        )
        for name in schemes
    }
    return rows, orders, reference_wall


def rows_frame(rows: Sequence[StepRow]) -> pd.DataFrame:
    """The study table as a DataFrame."""
    return pd.DataFrame([asdict(r) for r in rows])


def format_table(rows: Sequence[StepRow], orders: dict[str, float | None]) -> str:
    """Plain-text table of the study (adaptive rows: ``rtol`` in the step column)."""
    lines = [
        f"{'scheme':28s} {'step':>10s} {'speed err':>10s} {'(rel)':>9s} {'head err':>10s} "
        f"{'(rel)':>9s} {'torque err':>10s} {'x1/y1 err [m]':>13s} {'steps':>6s} "
        f"{'rejected':>8s} {'wall [s]':>9s}"
    ]
    for r in rows:
        where = f"rtol {r.rtol:.0e}" if r.rtol is not None else f"{r.step * 1e3:.3g}ms"
        lines.append(
            f"{r.scheme:28s} {where:>10s} {r.speed_error_max:10.3e} "
            f"{r.speed_error_rel:9.2e} {r.head_error_max:10.3e} {r.head_error_rel:9.2e} "
            f"{r.torque_error_max:10.3e} {r.displacement_error_max:13.3e} {r.steps:6d} "
            f"{r.rejected:8d} {r.wall_s:9.2f}"
        )
    lines.append(
        "observed order of the speed error (fixed steps): "
        + ", ".join(f"{k} {v:.2f}" if v is not None else f"{k} n/a" for k, v in orders.items())
    )
    return "\n".join(lines)


def plot_study(rows: Sequence[StepRow], out_dir: Path, title: str = "") -> dict[str, Path]:
    """Log-log plots: error against the step (adaptive rows at their mean step; order-1 and
    order-2 guide slopes, ticks at the fixed steps run) and error against wall time, fixed
    steps as lines and adaptive steps as open markers, per scheme; ``title`` names the
    scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    from .plotting import save_figure

    frame = rows_frame(rows)
    if "rtol" not in frame:
        frame["rtol"] = None
    fixed = frame[frame["rtol"].isna()]
    adaptive = frame[frame["rtol"].notna()].copy()
    adaptive["step"] = adaptive["mean_step"]
    files = {}
    steps = np.array(sorted(fixed["step"].unique()), dtype=float)
    for xkey, xlabel, fname in (
        ("step", "communication step (adaptive: mean step) [ms]", "error_vs_step.png"),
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
            colors: dict[str, Any] = {}
            for scheme, group in fixed.groupby("scheme", sort=False):
                (line,) = ax.loglog(group[xkey], group[col], "o-", label=scheme)
                colors[str(scheme)] = line.get_color()
            for scheme, group in adaptive.groupby("scheme", sort=False):
                ax.loglog(
                    group[xkey],
                    group[col],
                    "s--",
                    mfc="none",
                    color=colors.get(str(scheme)),
                    label=f"{scheme}, adaptive",
                )
            if xkey == "step" and steps.size > 1:
                errors = fixed[col].to_numpy(dtype=float)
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
