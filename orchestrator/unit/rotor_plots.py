"""Figures of a :class:`~hydrocosim.unit.rotor.RotorAnalysis` in the manner of ROSS: each takes
the analysis and an optional figure and returns the figure."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure

from hydrocosim.fmus.physics.rotor_linear import RPM

if TYPE_CHECKING:  # rotor imports this module in its plot methods
    from .rotor import RotorAnalysis


def _mark_speeds(a: RotorAnalysis, ax: Any) -> None:
    ax.axvline(1.0, color="0.3", ls="--", lw=0.8, label="rated")
    ax.axvline(a.runaway_speed, color="r", ls="--", lw=0.8, label="runaway")
    for c in a.critical_speeds:
        if c.whirl == "forward":
            ax.axvline(c.speed, color="tab:orange", ls=":", lw=1.0)


def plot_campbell(a: RotorAnalysis, fig: Figure | None = None) -> Figure:
    """Campbell diagram: damped natural frequencies [Hz] of the forward and backward whirl
    against rotation speed [pu], the 1x line, the critical speeds, rated and runaway."""
    fig = fig or Figure(figsize=(8.0, 5.0), layout="constrained")
    ax = fig.subplots()
    x = a.speeds
    ax.plot(x, a.frame["fw_frequency_hz"], "-", color="tab:blue", label="forward whirl")
    ax.plot(x, a.frame["bw_frequency_hz"], "--", color="tab:green", label="backward whirl")
    ax.plot(x, x * a.omega_r / (2.0 * math.pi), ":", color="k", label="1x")
    for c in a.critical_speeds:
        marker = "o" if c.whirl == "forward" else "s"
        ax.plot(c.speed, c.frequency_hz, marker, color="tab:orange", mfc="none", ms=9)
        ax.annotate(
            f"{c.whirl[0].upper()}W critical\n{c.speed:.4f} pu, {c.rpm:.1f} r/min",
            (c.speed, c.frequency_hz),
            textcoords="offset points",
            xytext=(12, -28 if c.whirl == "forward" else 8),
            fontsize="small",
        )
    _mark_speeds(a, ax)
    top = max(float(a.frame["fw_frequency_hz"].max()), 1.0) * 1.6
    ax.set_ylim(0.0, top)
    ax.set_xlim(x[0], x[-1])
    ax.set_xlabel("rotation speed X [pu of rated]")
    ax.set_ylabel("damped natural frequency [Hz]")
    sec = ax.secondary_xaxis(
        "top",
        functions=(
            lambda x: np.asarray(x) * a.omega_r * RPM,
            lambda n: np.asarray(n) / (a.omega_r * RPM),
        ),
    )
    sec.set_xlabel("rotation speed [r/min]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize="small")
    ax.set_title(f"Campbell diagram ({a.label()})", fontsize="medium")
    # the whirl pair splits by a few 1e-4 Hz only: a zoom of the natural frequencies
    zoom = ax.inset_axes((0.55, 0.55, 0.42, 0.3))
    fw, bw = a.frame["fw_frequency_hz"], a.frame["bw_frequency_hz"]
    zoom.plot(x, fw, "-", color="tab:blue", lw=1.0)
    zoom.plot(x, bw, "--", color="tab:green", lw=1.0)
    lo, hi = float(min(fw.min(), bw.min())), float(max(fw.max(), bw.max()))
    pad = max(hi - lo, 1e-6) * 0.15
    zoom.set_ylim(lo - pad, hi + pad)
    zoom.set_xlim(x[0], x[-1])
    zoom.tick_params(labelsize="x-small")
    zoom.set_title("natural frequencies [Hz], zoom", fontsize="x-small")
    zoom.grid(True, alpha=0.3)
    return fig


def plot_stability(a: RotorAnalysis, fig: Figure | None = None) -> Figure:
    """Log decrement of both whirl modes against speed, with the instability onset."""
    fig = fig or Figure(figsize=(8.0, 4.0), layout="constrained")
    ax = fig.subplots()
    x = a.speeds
    ax.plot(x, a.frame["fw_log_decrement"], "-", color="tab:blue", label="forward whirl")
    ax.plot(x, a.frame["bw_log_decrement"], "--", color="tab:green", label="backward")
    ax.axhline(0.0, color="k", lw=0.8)
    _mark_speeds(a, ax)
    if a.instability_onset is not None:
        ax.axvline(a.instability_onset, color="m", lw=1.2, label="instability onset")
        text = f"onset of instability at {a.instability_onset:.4f} pu"
    else:
        low = a.frame[["fw_log_decrement", "bw_log_decrement"]].min(axis=1).min()
        text = f"stable over {x[0]:g}–{x[-1]:g} pu (min log decrement {low:.3f})"
    ax.text(0.02, 0.04, text, transform=ax.transAxes, fontsize="small")
    ax.set_ylim(bottom=min(0.0, float(np.nanmin(a.frame["fw_log_decrement"]))) - 0.02)
    ax.set_xlim(x[0], x[-1])
    ax.set_xlabel("rotation speed X [pu of rated]")
    ax.set_ylabel("log decrement [-]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize="small")
    ax.set_title(f"Stability ({a.label()})", fontsize="medium")
    return fig


def plot_unbalance_response(a: RotorAnalysis, fig: Figure | None = None) -> Figure:
    """Steady 1x amplitude (orbit semi-major axis) of rotor and runner [mm] and the rotor's
    phase against speed, critical speeds marked."""
    fig = fig or Figure(figsize=(8.0, 5.5), layout="constrained")
    ax, ph = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    x = a.speeds
    ax.semilogy(x, a.frame["rotor_amplitude_mm"], "-", label="rotor (x1, y1)")
    ax.semilogy(x, a.frame["runner_amplitude_mm"], "--", label="runner (x2, y2)")
    _mark_speeds(a, ax)
    ax.set_ylabel("1x amplitude [mm]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    ph.plot(x, a.frame["rotor_phase_deg"], "-", lw=1.0)
    ph.set_ylabel("phase x1 [deg]")
    ph.set_xlabel("rotation speed X [pu of rated]")
    ph.grid(True, alpha=0.3)
    ph.set_xlim(x[0], x[-1])
    ax.set_title(
        "Steady 1x response to the rotating forces: mass unbalance (∝ ω²), misalignment and "
        f"hydraulic imbalance\n({a.label()})",
        fontsize="medium",
    )
    if x.size and x[0] < 0.05:  # at standstill only the forces that do not grow with ω remain
        held = "held at rated flow" if a.hydraulics == "rated" else "with Q = X"
        ax.annotate(
            f"{a.frame['rotor_amplitude_mm'].iloc[0]:.2f} mm at 0 pu: the static deflection\n"
            "under misalignment k2·r and hydraulic imbalance\n"
            f"K_h·Q² ({held}); the unbalance force vanishes",
            (x[0], float(a.frame["rotor_amplitude_mm"].iloc[0])),
            xytext=(0.36, 0.1), textcoords="axes fraction", fontsize="x-small",
            arrowprops={"arrowstyle": "->", "lw": 0.7},
            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.9},
        )  # fmt: skip
    return fig
