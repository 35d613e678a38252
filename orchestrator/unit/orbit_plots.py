"""The shaft's plots of a run: orbits over chosen time windows and the spectrogram of x1 with
the 1x line and the critical speeds (``orbits.png``, ``spectrogram.png`` of a closure law;
:mod:`hydrocosim.unit.plotting` writes them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .vibration import critical_passages, shaft_speed_pu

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
