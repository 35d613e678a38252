"""Figures like the paper's Figs. 5–13 (matplotlib, PNG).

Figures are made with :class:`matplotlib.figure.Figure` directly (Agg canvas, no pyplot
state), so plotting works headless and in worker processes.

Each ``plot_*`` function takes data and an optional figure and returns the figure;
``save_*`` functions write PNGs atomically.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ..errors import printable
from ..results import atomic_write
from .scenario import Scenario
from .vibration import (
    critical_passages,
    scenario_critical_speeds,
    scenario_overrides,
    shaft_speed_pu,
)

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


def _figure(
    fig: Figure | None, rows: int, cols: int, size: tuple[float, float]
) -> tuple[Figure, np.ndarray]:
    if fig is None:
        fig = Figure(figsize=size, layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    return fig, axes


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
        if not all(np.isnan(pvals)):  # no bar where the paper has no such case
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


def save_figure(fig: Figure, path: Path, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG, atomically."""
    path = Path(path)
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=dpi, metadata={"Software": None}))
    return path


DYNAMIC_RANGE = 1e-2
"""Smallest amplitude shown in a spectrogram, relative to its largest (40 dB: below the Hann
window's sidelobes, -31 dB)."""
ORBIT_HALF_WINDOW = 0.75
"""Half width [s] of the orbit windows centred on an event (about two revolutions at rated)."""


def orbit_windows(
    frame: pd.DataFrame,
    formulation: str,
    closing_time: float | None = None,
    critical_speeds: Sequence[float] = (),
) -> dict[str, tuple[float, float]]:
    """Default orbit windows [s]: the first second, the largest rotor amplitude over
    [0, ``closing_time``] (if given) and over the whole run (when it lies elsewhere), each
    passage through a critical speed, and the second before ``closing_time``; all clipped to
    the run."""
    t = frame["time"].to_numpy()
    if t.size < 2:
        return {}
    t0, t1 = float(t[0]), float(t[-1])
    half = ORBIT_HALF_WINDOW
    out = {"start": (t0, min(t0 + 1.0, t1))}
    if {"Shafting.x1", "Shafting.y1"} <= set(frame.columns):
        r = np.hypot(frame["Shafting.x1"].to_numpy(), frame["Shafting.y1"].to_numpy())
        peak = int(np.argmax(r))
        if closing_time is not None:
            k = int(np.argmax(np.where(t <= closing_time + 1e-9, r, -np.inf)))
            label = f"max over [0, T_close] (t = {t[k]:.2f} s)"
            out[label] = (max(t0, t[k] - half), min(t1, t[k] + half))
            if abs(t[peak] - t[k]) > half:
                label = f"max over the run (t = {t[peak]:.2f} s)"
                out[label] = (max(t0, t[peak] - half), min(t1, t[peak] + half))
        else:
            label = f"max over the run (t = {t[peak]:.2f} s)"
            out[label] = (max(t0, t[peak] - half), min(t1, t[peak] + half))
    speed = shaft_speed_pu(frame, formulation)
    for c in critical_speeds:
        for tc in critical_passages(t, speed, c) if speed is not None else []:
            out[f"critical {c:.3f} pu (t = {tc:.2f} s)"] = (max(t0, tc - half), min(t1, tc + half))
    if closing_time is not None and t0 < closing_time - 1.0 <= t1:
        out["before T_close"] = (closing_time - 1.0, min(closing_time, t1))
    kept: dict[str, tuple[float, float]] = {}
    for name, (a, b) in out.items():  # in order of importance; a window mostly shown is left
        if b > a and all(min(b, d) - max(a, c) < 0.5 * (b - a) for c, d in kept.values()):
            kept[name] = (a, b)
    return dict(sorted(kept.items(), key=lambda item: item[1][0]))


RUNNER_DISTINCT = 0.02
"""The runner's orbit is drawn beside the rotor's only where they differ by more than this
fraction of the rotor's amplitude (the runner offset r is micrometres: the two coincide)."""


def plot_orbits(
    frame: pd.DataFrame,
    windows: Mapping[str, tuple[float, float]],
    title: str = "",
    fig: Figure | None = None,
) -> Figure:
    """Orbits of the rotor (x1, y1) [mm] over the given time windows, one panel each (a dot
    marks the start of the window); the runner's (x2, y2) too where it can be told from the
    rotor's (:data:`RUNNER_DISTINCT`), else the largest distance between them is noted."""
    n = max(1, len(windows))
    cols = n if n <= 3 else (2 if n == 4 else 3)  # no empty panels for 1-4 and 6 windows
    rows = -(-n // cols)
    if fig is None:
        # fixed margins, not the constrained layout: a run writes this figure for every
        # closure law, and the layout engine would double its cost
        fig = Figure(figsize=(3.6 * cols + 0.4, 3.6 * rows + 0.9))
        top = 1.0 - 0.9 / (3.6 * rows + 0.9)
        fig.subplots_adjust(left=0.1, right=0.97, bottom=0.08, top=top, wspace=0.4, hspace=0.55)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    t = frame["time"].to_numpy()
    cols_rotor, cols_runner = ("Shafting.x1", "Shafting.y1"), ("Shafting.x2", "Shafting.y2")
    have_runner = set(cols_runner) <= set(frame.columns)
    gap = 0.0
    for ax, (name, (a, b)) in zip(axes, windows.items(), strict=False):
        m = (t >= a) & (t <= b)
        if not (set(cols_rotor) <= set(frame.columns) and m.any()):
            continue
        x, y = (frame[c].to_numpy()[m] * 1e3 for c in cols_rotor)
        line = ax.plot(x, y, "-", lw=0.8, label="rotor (x1, y1)")[0]
        ax.plot(x[0], y[0], "o", ms=3, color=line.get_color())
        if have_runner:
            x2, y2 = (frame[c].to_numpy()[m] * 1e3 for c in cols_runner)
            distance = float(np.max(np.hypot(x2 - x, y2 - y)))
            gap = max(gap, distance)
            if distance > RUNNER_DISTINCT * float(np.max(np.hypot(x, y))):
                ax.plot(x2, y2, "--", lw=0.8, label="runner (x2, y2)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.yaxis.set_major_locator(MaxNLocator(5))
        ax.set_title(f"{name}\n[{a:.2f}, {b:.2f}] s", fontsize="small")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.grid(True, alpha=0.3)
    for ax in axes[len(windows) :]:
        ax.set_visible(False)
    axes[0].legend(loc="upper right", fontsize="x-small")
    note = (
        f"runner orbit within {gap * 1e3:.1f} µm of the rotor's: drawn where it differs"
        if have_runner
        else ""
    )
    if title or note:
        fig.suptitle("\n".join(x for x in (title, note) if x), fontsize="medium")
    return fig


def plot_spectrogram(
    frame: pd.DataFrame,
    formulation: str,
    omega_r: float,
    critical_speeds: Sequence[float] = (),
    title: str = "",
    window: float = 2.0,
    fig: Figure | None = None,
) -> Figure:
    """Spectrogram (waterfall seen from above) of the rotor displacement x1: 0-peak amplitude
    [mm] against time and frequency [Hz] (Hann window of ``window`` seconds, 90 % overlap),
    with the 1x line omega(t)/2 pi (``omega_r`` [rad/s] is the rated speed) and each critical
    speed [pu] as its frequency and the times the 1x line passes it. Components below the 1x
    line are sub-synchronous (the free whirl at the natural frequency after the rejection)."""
    from matplotlib.colors import LogNorm
    from scipy.signal import spectrogram

    t = frame["time"].to_numpy()
    x = frame["Shafting.x1"].to_numpy()
    dt = float(np.median(np.diff(t)))
    n = max(16, min(len(x), round(window / dt)))
    f, tt, mag = spectrogram(
        x - x.mean(),
        fs=1.0 / dt,
        window="hann",
        nperseg=n,
        noverlap=int(0.9 * n),
        nfft=max(4 * n, 1024),
        scaling="spectrum",
        mode="magnitude",
    )
    amplitude = 2.0 * mag * 1e3  # one-sided magnitude of a sine of amplitude A is A/2; m → mm
    speed = shaft_speed_pu(frame, formulation)
    one_x = None if speed is None else speed * omega_r / (2.0 * np.pi)
    top = 1.3 * float(np.max(one_x)) if one_x is not None else 10.0
    keep = f <= max(top, 2.0)
    if fig is None:  # fixed margins (cheaper than the constrained layout, as plot_orbits)
        fig = Figure(figsize=(9.0, 5.0))
        fig.subplots_adjust(left=0.07, right=0.98, bottom=0.1, top=0.93)
    ax = fig.subplots()
    peak = float(amplitude[keep].max()) if amplitude[keep].size else 1.0
    mesh = ax.pcolormesh(
        tt + t[0],
        f[keep],
        np.maximum(amplitude[keep], peak * DYNAMIC_RANGE),
        shading="auto",
        norm=LogNorm(vmin=peak * DYNAMIC_RANGE, vmax=peak),
        cmap="viridis",
    )
    fig.colorbar(mesh, ax=ax, label="x1 amplitude [mm]")
    if one_x is not None:
        ax.plot(t, one_x, color="w", lw=1.0, ls="--", label="1x rotation")
    for c in critical_speeds:
        fc = c * omega_r / (2.0 * np.pi)
        ax.axhline(fc, color="tab:orange", lw=1.0, ls=":", label=f"critical {c:.3f} pu")
        for tc in critical_passages(t, speed, c) if speed is not None else []:
            ax.axvline(tc, color="tab:orange", lw=1.0)
            ax.annotate(
                f"1x = critical\nt = {tc:.2f} s", (tc, fc), xytext=(-8, 14),
                textcoords="offset points", ha="right", color="black", fontsize="small",
                bbox={"boxstyle": "round", "fc": "white", "ec": "tab:orange", "alpha": 0.9},
            )  # fmt: skip
    ax.set_ylim(0.0, max(top, 2.0))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("frequency [Hz]")
    ax.legend(loc="upper right", fontsize="small")
    ax.set_title(title or "Spectrogram of x1", fontsize="medium")
    return fig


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


def save_run_plots(frame: pd.DataFrame, scenario: Scenario, out_dir: Path) -> dict[str, Path]:
    """Write ``timeseries.png`` and ``displacements.png`` of one run into ``out_dir``, for a
    run with a surge tank ``tank.png``, and for a closure law also ``orbits.png`` and
    ``spectrogram.png`` (marked with the shaft's forward critical speeds,
    :func:`hydrocosim.unit.rotor.critical_speeds`)."""
    from hydrocosim.fmus.physics.parameters import parameter_values

    from .summary import TANK_LEVEL

    title = printable(  # control characters of a case shown as escapes, not glyphs
        f"case {scenario.scenario.case} ({scenario.scenario.parameter_set}, "
        f"{scenario.scenario.formulation})"
    )
    out_dir = Path(out_dir)
    t_close = scenario.governor.closure_law().closing_time() if scenario.is_closure_law else None
    files = {
        "plot_timeseries": save_figure(
            plot_time_series(frame, scenario.scenario.formulation, title),
            out_dir / "timeseries.png",
        ),
        "plot_displacements": save_figure(
            plot_displacements(frame, title, closing_time=t_close), out_dir / "displacements.png"
        ),
    }
    values = parameter_values(scenario.scenario.parameter_set, scenario_overrides(scenario))
    if scenario.parameters.get("surge_tank") is True and TANK_LEVEL in frame.columns:
        limits = (values.get("z_min"), values.get("z_max"))
        files["plot_tank"] = save_figure(
            plot_tank_level(frame, f"Surge tank level, {title}", limits), out_dir / "tank.png"
        )
    if scenario.is_closure_law and "Shafting.x1" in frame.columns and len(frame) > 16:
        formulation = scenario.scenario.formulation
        critical = scenario_critical_speeds(scenario)
        windows = orbit_windows(frame, formulation, t_close, critical)
        files["plot_orbits"] = save_figure(
            plot_orbits(frame, windows, f"Orbits, {title}"), out_dir / "orbits.png"
        )
        files["plot_spectrogram"] = save_figure(
            plot_spectrogram(
                frame, formulation, values["omega_r"], critical, f"Spectrogram of x1, {title}"
            ),
            out_dir / "spectrogram.png",
        )
    return files
