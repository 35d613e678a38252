"""Figures like the paper's Figs. 5–13 (matplotlib, PNG).

Figures are made with :class:`matplotlib.figure.Figure` directly (Agg canvas, no pyplot
state), so plotting works headless and in worker processes.

Each ``plot_*`` function takes data and an optional figure and returns the figure;
``save_*`` functions write PNGs atomically.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..errors import printable
from .figures import figure as _figure
from .figures import save_figure as save_figure
from .orbit_plots import orbit_windows as orbit_windows  # the shaft's plots, re-exported
from .orbit_plots import plot_orbits as plot_orbits
from .orbit_plots import plot_spectrogram as plot_spectrogram
from .scenario import Scenario
from .vibration import scenario_critical_speeds, scenario_overrides

HTGS_PANELS = (
    ("Shafting.speed", "speed"),
    ("PenstockTurbine.head", "head"),
    ("PenstockTurbine.flow", "flow"),
    ("PenstockTurbine.torque", "torque"),
    ("GovernorServo.opening", "GV opening"),
)
"""Hydraulic/governing quantities plotted over time: column, label."""
SHAFT_PANELS = (
    ("Shafting.x1", "rotor x1"),
    ("Shafting.y1", "rotor y1"),
    ("Shafting.x2", "runner x2"),
    ("Shafting.y2", "runner y2"),
)
"""Displacements plotted over time [mm]."""


def plot_time_series(
    frame: pd.DataFrame, formulation: str, title: str = "", fig: Figure | None = None
) -> Figure:
    """Speed, head, flow, torque and opening over time (cf. Figs. 5–6, 8–9, 11–12 a–d)."""
    panels = [(c, label) for c, label in HTGS_PANELS if c in frame.columns]
    fig, axes = _figure(fig, max(len(panels), 1), 1, (8.0, 1.8 * max(len(panels), 1) + 0.6))
    unit = "pu" if formulation == "per-unit" else "pu deviation"
    t = frame["time"].to_numpy()
    for ax, (col, label) in zip(axes, panels, strict=False):
        ax.plot(t, frame[col].to_numpy(), lw=1.0)
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    return fig


ENVELOPE_CYCLES = 40
"""More revolutions than this in a displacement plot, and it shows the envelope: at 8 in and
110 dpi a revolution then gets fewer than about 20 pixels and the trace becomes a solid band."""


def envelope(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Upper and lower envelope of an oscillation, through its peaks and troughs (one per
    revolution), interpolated onto ``t``: (t, upper, lower)."""
    from scipy.signal import find_peaks

    peaks, troughs = find_peaks(x)[0], find_peaks(-x)[0]
    if peaks.size < 2 or troughs.size < 2:
        return t, x, x
    upper = np.interp(t, t[peaks], x[peaks])
    lower = np.interp(t, t[troughs], x[troughs])
    return t, upper, lower


def revolutions(x: np.ndarray) -> int:
    """The number of oscillations of ``x`` about its mean (half its zero crossings)."""
    d = x - float(np.mean(x)) if x.size else x
    return int(np.count_nonzero(d[:-1] * d[1:] < 0.0) // 2)


def plot_displacements(
    frame: pd.DataFrame,
    title: str = "",
    fig: Figure | None = None,
    closing_time: float | None = None,
) -> Figure:
    """Rotor (x1, y1) and runner (x2, y2) displacements over time [mm] (Figs. e–h); a run of
    more than :data:`ENVELOPE_CYCLES` revolutions as its envelope (peaks and troughs of each
    revolution), the band between them shaded; ``closing_time`` marked."""
    panels = [(c, label) for c, label in SHAFT_PANELS if c in frame.columns]
    fig, axes = _figure(fig, max(len(panels), 1), 1, (8.0, 1.8 * max(len(panels), 1) + 0.6))
    t = frame["time"].to_numpy()
    long = bool(panels) and revolutions(frame[panels[0][0]].to_numpy()) > ENVELOPE_CYCLES
    for ax, (col, label) in zip(axes, panels, strict=False):
        x = frame[col].to_numpy() * 1e3
        if long:
            _, upper, lower = envelope(t, x)
            ax.fill_between(t, lower, upper, color="C0", alpha=0.25, lw=0)
            ax.plot(t, upper, color="C0", lw=0.9, label="envelope (peak of each revolution)")
            ax.plot(t, lower, color="C0", lw=0.9)
        else:
            ax.plot(t, x, lw=0.6)
        if closing_time is not None and t.size and t[0] < closing_time <= t[-1]:
            ax.axvline(closing_time, color="0.4", ls="--", lw=0.8, label="T_close")
        ax.set_ylabel(f"{label} [mm]")
        ax.grid(True, alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(loc="upper left", fontsize="x-small")
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    return fig


def plot_comparison(records: Sequence[dict[str, Any]], fig: Figure | None = None) -> Figure:
    """Maximum speed, head and rotor amplitude across closure-law cases, beside the paper's
    values (Fig. 13). ``records`` are summaries (:func:`hydrocosim.unit.summary.summarize`)."""
    rows = [r for r in records if r.get("closing_time") is not None]
    sets = sorted({r["parameter_set"] for r in rows})
    cases = sorted({r["case"] for r in rows}, key=_case_key)
    quantities = (
        ("speed_max", "max speed X [pu]"),
        ("head_max", "max head H [pu]"),
        ("rotor_radial_max_mm", "max rotor amplitude [mm]\n(sim. radial, paper x)"),
    )
    if fig is None:
        fig = Figure(figsize=(10.0, 8.0), layout="constrained")
    axes = fig.subplots(len(quantities), 1, sharex=True)
    x = np.arange(len(cases))
    width = 0.8 / (len(sets) + 1)
    paper_keys = {
        "speed_max": "speed_max",
        "head_max": "head_max",
        "rotor_radial_max_mm": "rotor_x_max_mm",
    }
    for ax, (key, label) in zip(axes, quantities, strict=True):
        for j, s in enumerate(sets):
            by_case = {r["case"]: r.get(key) for r in rows if r["parameter_set"] == s}
            vals = [by_case.get(c) if by_case.get(c) is not None else np.nan for c in cases]
            ax.bar(x + (j - len(sets) / 2) * width, vals, width, label=f"simulated ({s})")
        paper = {r["case"]: r.get("paper", {}).get(paper_keys[key]) for r in rows}
        pvals = [paper.get(c) if paper.get(c) is not None else np.nan for c in cases]
        if not np.all(np.isnan(np.asarray(pvals, dtype=float))):  # no bar: no such case
            ax.bar(x + (len(sets) / 2) * width, pvals, width, label="paper", color="0.6")
        if key == "speed_max":
            ax.axhline(1.45, color="r", ls="--", lw=0.8, label="NB/T 10342 limit")
        if key == "head_max":
            ax.axhline(1.30, color="r", ls="--", lw=0.8)
        if key != "rotor_radial_max_mm":
            ax.set_ylim(bottom=1.0)  # per-unit maxima: rises above rated
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    fig.legend(
        *axes[0].get_legend_handles_labels(),
        loc="outside lower center",
        ncol=len(sets) + 2,
        fontsize="small",
    )
    axes[-1].set_xticks(x, [printable(f"case {c}") for c in cases], rotation=45)
    fig.suptitle(
        "Closure laws: maxima over the whole run, rotor amplitude over [0, T_close] (cf. Fig. 13)"
    )
    return fig


def plot_windows(summaries: Sequence[dict[str, Any]], fig: Figure | None = None) -> Figure:
    """Rotor displacement x1, y1 over time of the cases with metric windows, one row each, with
    the windows shaded (the load rejections of Fig. 3). Reads each run's results.parquet."""
    from ..results import read_parquet

    rows = [s for s in summaries if s.get("out_dir") and any(k.startswith("window_") for k in s)]
    if fig is None:
        fig = Figure(figsize=(10.0, 2.6 * max(1, len(rows))), layout="constrained")
    axes = np.atleast_1d(fig.subplots(max(1, len(rows)), 1, sharex=True))
    for ax, s in zip(axes, rows, strict=False):
        frame, _ = read_parquet(Path(s["out_dir"]) / "results.parquet")
        t = frame["time"].to_numpy()
        ax.plot(t, frame["Shafting.x1"].to_numpy() * 1e3, lw=0.5, label="x1")
        ax.plot(t, frame["Shafting.y1"].to_numpy() * 1e3, lw=0.5, label="y1", alpha=0.7)
        ax.set_ylabel(printable(s["case"]) + "\n[mm]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper left", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Generator-rotor displacement at load rejection (cf. Fig. 3)")
    return fig


def _case_key(case: str) -> tuple:
    try:
        return (0, tuple(int(p) for p in case.split(".")))
    except ValueError:
        return (1, case)


def plot_tank_level(
    frame: pd.DataFrame,
    title: str = "",
    limits: tuple[float | None, float | None] = (None, None),
    fig: Figure | None = None,
) -> Figure:
    """The surge tank level z [m] over time with its initial (steady) level, the upsurge and
    downsurge marked with their times, and the level limits (``limits``: tunnel crown z_min
    and overflow z_max [m], where known) as dashed lines."""
    from .summary import TANK_LEVEL, surge_tank_metrics

    if fig is None:
        fig = Figure(figsize=(8.0, 3.6), layout="constrained")
    ax = fig.subplots()
    t, z = frame["time"].to_numpy(), frame[TANK_LEVEL].to_numpy()
    m = surge_tank_metrics(frame)
    ax.plot(t, z, lw=1.0, label="tank level z")
    ax.axhline(m["tank_level_initial"], color="0.5", lw=0.8, ls=":", label="initial level")
    middle = 0.5 * (float(t[0]) + float(t[-1]))
    for key, sign, what in (("max", "+", "upsurge"), ("min", "−", "downsurge")):
        level, when = m[f"tank_level_{key}"], m[f"tank_level_{key}_time"]
        size = m[f"tank_{what}_m"]
        if size < 0.005:  # the level never went that way: nothing to mark
            continue
        right = when > middle  # the label on the side of the plot that has room
        ax.plot([when], [level], "o", ms=4, color="C3" if key == "max" else "C2")
        ax.annotate(
            f"{what} {sign}{size:.2f} m at t = {when:.2f} s", (when, level),
            xytext=(-6 if right else 6, 8 if key == "max" else -16), textcoords="offset points",
            ha="right" if right else "left", fontsize="small",
            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.9},
        )  # fmt: skip
    for value, name in zip(limits, ("tunnel crown z_min", "overflow z_max"), strict=True):
        if value is not None:
            ax.axhline(value, color="C3", lw=0.8, ls="--", label=name)
    if m["tank_level_note"]:
        ax.text(0.01, 0.02, m["tank_level_note"], transform=ax.transAxes, fontsize="x-small")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("level above the tailwater [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize="x-small")
    ax.set_title(title or "Surge tank level", fontsize="medium")
    return fig


def save_run_plots(
    frame: pd.DataFrame, scenario: Scenario, out_dir: Path, prefix: str = ""
) -> dict[str, Path]:
    """Write ``timeseries.png`` and ``displacements.png`` of one run into ``out_dir``, for a
    run with a surge tank ``tank.png``, and for a closure law also ``orbits.png`` and
    ``spectrogram.png`` (marked with the shaft's forward critical speeds,
    :func:`hydrocosim.unit.rotor.critical_speeds`); ``prefix`` starts each file name and key
    (a plant's unit: ``unit1-timeseries.png``)."""
    from hydrocosim.fmus.physics.parameters import parameter_values

    from .summary import TANK_LEVEL

    title = printable(  # control characters of a case shown as escapes, not glyphs
        f"case {scenario.scenario.case} ({scenario.scenario.parameter_set}, "
        f"{scenario.scenario.formulation})"
    )
    out_dir = Path(out_dir)
    t_close = scenario.governor.closure_law().closing_time() if scenario.is_closure_law else None
    files = {
        f"plot_{prefix}timeseries": save_figure(
            plot_time_series(frame, scenario.scenario.formulation, title),
            out_dir / f"{prefix}timeseries.png",
        ),
        f"plot_{prefix}displacements": save_figure(
            plot_displacements(frame, title, closing_time=t_close),
            out_dir / f"{prefix}displacements.png",
        ),
    }
    values = parameter_values(scenario.scenario.parameter_set, scenario_overrides(scenario))
    if scenario.parameters.get("surge_tank") is True and TANK_LEVEL in frame.columns:
        limits = (values.get("z_min"), values.get("z_max"))
        files[f"plot_{prefix}tank"] = save_figure(
            plot_tank_level(frame, f"Surge tank level, {title}", limits),
            out_dir / f"{prefix}tank.png",
        )
    if scenario.is_closure_law and "Shafting.x1" in frame.columns and len(frame) > 16:
        formulation = scenario.scenario.formulation
        critical = scenario_critical_speeds(scenario)
        windows = orbit_windows(frame, formulation, t_close, critical)
        files[f"plot_{prefix}orbits"] = save_figure(
            plot_orbits(frame, windows, f"Orbits, {title}"), out_dir / f"{prefix}orbits.png"
        )
        files[f"plot_{prefix}spectrogram"] = save_figure(
            plot_spectrogram(
                frame, formulation, values["omega_r"], critical, f"Spectrogram of x1, {title}"
            ),
            out_dir / f"{prefix}spectrogram.png",
        )
    return files
