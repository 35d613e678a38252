"""Plots an engineer reads: long runs as envelopes, orbit panels that are neither empty nor
hidden under each other, labels that say which maximum they mark, readable notes, the surge
tank's level with its upsurge and downsurge, no bar for a value the paper does not have, the
step study with its scenario, steps and guide slopes, and a unit on every axis."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import PolyCollection

from hydrocosim.unit.plotting import (
    ENVELOPE_CYCLES,
    envelope,
    orbit_windows,
    plot_comparison,
    plot_displacements,
    plot_orbits,
    plot_spectrogram,
    plot_tank_level,
    plot_time_series,
    revolutions,
)
from hydrocosim.unit.summary import TANK_LEVEL, surge_tank_metrics


def _shaft(t: np.ndarray, amplitude: np.ndarray, hz: float = 3.2, offset: float = 0.0):
    phase = 2 * np.pi * hz * t
    x1, y1 = amplitude * np.cos(phase), amplitude * np.sin(phase)
    return {
        "time": t,
        "Shafting.speed": 1.0 + 0.5 * np.sin(np.pi * t / t[-1]),
        "Shafting.x1": x1,
        "Shafting.y1": y1,
        "Shafting.x2": x1 + offset,
        "Shafting.y2": y1,
    }


def _closure_frame() -> pd.DataFrame:
    """A 24-s run whose orbit grows to 0.7 mm at T_close = 20 s and peaks at 1.8 mm at 22 s."""
    t = np.round(np.arange(0.0, 24.0001, 0.01), 10)
    amplitude = np.where(t <= 20, 2e-4 + 2.5e-5 * t, 7e-4 + 1.1e-3 * np.exp(-((t - 22) ** 2)))
    return pd.DataFrame(_shaft(t, amplitude))


def _units(fig) -> None:
    """Every visible axis of ``fig`` says its unit (categorical case axes excepted)."""
    for ax in fig.axes:
        if not ax.get_visible() or ax.get_label() == "<colorbar>":
            continue
        assert "[" in ax.get_ylabel(), (ax.get_title(), ax.get_ylabel())
        if ax.get_xlabel():
            assert "[" in ax.get_xlabel(), ax.get_xlabel()


def test_a_long_run_shows_the_envelope_of_its_displacements():
    t = np.round(np.arange(0.0, 60.0001, 0.01), 10)
    amplitude = 2e-4 * (1 + 0.2 * (t > 20))
    frame = pd.DataFrame(_shaft(t, amplitude))
    assert revolutions(frame["Shafting.x1"].to_numpy()) > ENVELOPE_CYCLES
    fig = plot_displacements(frame, "load step")
    ax = fig.axes[0]
    band = [c for c in ax.collections if isinstance(c, PolyCollection)]
    upper = next(line for line in ax.lines if "envelope" in line.get_label())
    assert band and upper.get_ydata().max() == pytest.approx(0.24, rel=1e-3)  # [mm]
    settled = upper.get_ydata()[t > 25]
    assert np.ptp(settled) < 0.01 * settled.max()  # one line, not a band of 190 revolutions
    _, up, low = envelope(t, frame["Shafting.x1"].to_numpy())
    assert np.all(up >= low)
    _units(fig)
    # a short run keeps its trace: every sample drawn
    short = pd.DataFrame(_shaft(t[:300], amplitude[:300]))
    ax = plot_displacements(short).axes[0]
    assert not ax.collections and len(ax.lines[0].get_ydata()) == 300


def test_orbit_panels_name_both_maxima_and_are_never_empty_or_hidden():
    frame = _closure_frame()
    windows = orbit_windows(frame, "per-unit", closing_time=20.0)
    assert list(windows) == [
        "start",
        "max over [0, T_close] (t = 20.00 s)",
        "max over the run (t = 22.00 s)",
    ]  # "before T_close" overlaps the window at T_close by more than half: left out
    starts = [a for a, _ in windows.values()]
    assert starts == sorted(starts)
    for n in (1, 2, 3, 4, 6):
        picked = dict(list({f"w{i}": (i, i + 1.0) for i in range(n)}.items()))
        fig = plot_orbits(frame, picked, "orbits")
        assert sum(ax.get_visible() for ax in fig.axes) == len(fig.axes) == n
    # the runner, micrometres from the rotor, is noted, not drawn on top of it
    fig = plot_orbits(frame, windows, "orbits")
    assert all(
        len([line for line in ax.lines if "runner" in line.get_label()]) == 0 for ax in fig.axes
    )
    assert "runner orbit within 0.0 µm" in fig.texts[0].get_text()
    _units(fig)
    apart = pd.DataFrame(_shaft(frame["time"].to_numpy(), np.full(len(frame), 2e-4), offset=1e-4))
    fig = plot_orbits(apart, {"w": (0.0, 1.0)})
    assert [line.get_label() for line in fig.axes[0].lines if "(" in line.get_label()] == [
        "rotor (x1, y1)",
        "runner (x2, y2)",
    ]


def test_the_spectrogram_note_sits_on_a_white_box():
    frame = _closure_frame()
    fig = plot_spectrogram(frame, "per-unit", 20.0, [1.2])  # passed twice
    notes = [t for t in fig.axes[0].texts if t.get_text().startswith("1x = critical")]
    assert notes
    for note in notes:
        box = note.get_bbox_patch()
        assert box is not None and box.get_facecolor()[:3] == (1.0, 1.0, 1.0)
        assert note.get_color() == "black"
    _units(fig)


def test_the_surge_tank_level_gives_upsurge_and_downsurge_with_times():
    t = np.round(np.arange(0.0, 27.0001, 0.01), 10)
    z = 61.0 + 2.0 * np.sin(2 * np.pi * t / 24.0) - 0.5 * np.exp(-((t - 1.0) ** 2) * 20)
    frame = pd.DataFrame({"time": t, TANK_LEVEL: z})
    m = surge_tank_metrics(frame)
    k, j = int(np.argmax(z)), int(np.argmin(z))
    assert m["tank_level_initial"] == z[0]
    assert m["tank_upsurge_m"] == pytest.approx(z[k] - z[0]) and m["tank_level_max_time"] == t[k]
    assert m["tank_downsurge_m"] == pytest.approx(z[0] - z[j]) and m["tank_level_min_time"] == t[j]
    assert m["tank_level_note"] is None  # both extremes inside the run
    rising = surge_tank_metrics(frame[frame["time"] <= 5.0])
    assert rising["tank_level_note"].startswith("the level is still rising at the end of the run")
    fig = plot_tank_level(frame, "tank", (50.0, 72.0))
    texts = " ".join(x.get_text() for x in fig.axes[0].texts)
    assert f"upsurge +{m['tank_upsurge_m']:.2f} m at t = {t[k]:.2f} s" in texts
    assert f"downsurge −{m['tank_downsurge_m']:.2f} m at t = {t[j]:.2f} s" in texts
    labels = [line.get_label() for line in fig.axes[0].lines]
    assert "overflow z_max" in labels and "tunnel crown z_min" in labels
    _units(fig)


def test_no_paper_bar_where_the_paper_has_no_such_case():
    runs = [
        {"case": "1.1", "parameter_set": "fit5", "closing_time": 20.0, "speed_max": 1.5,
         "head_max": 1.16, "rotor_radial_max_mm": 0.69, "paper": {"speed_max": 1.5}},
        {"case": "1.1-tank", "parameter_set": "fit5", "closing_time": 20.0, "speed_max": 1.51,
         "head_max": 1.17, "rotor_radial_max_mm": 0.65, "paper": {"note": "no surge tank"}},
    ]  # fmt: skip
    fig = plot_comparison(runs)
    speed, head = fig.axes[0], fig.axes[1]
    paper = [c for c in speed.containers if c.get_label() == "paper"]
    assert len(paper) == 1 and np.isnan(paper[0][1].get_height())  # none for 1.1-tank
    assert not [c for c in head.containers if c.get_label() == "paper"]  # none at all
    assert "over the whole run" in fig.get_suptitle()
    _units(fig)


def test_the_time_series_have_units():
    t = np.linspace(0, 10, 101)
    frame = pd.DataFrame(
        {"time": t, "Shafting.speed": t, "PenstockTurbine.head": t, "GovernorServo.opening": t}
    )
    _units(plot_time_series(frame, "per-unit", "x"))


def test_the_step_study_plot_names_its_scenario_steps_and_guide_slopes(tmp_path):
    import matplotlib.image

    from hydrocosim.unit.steps import StepRow, plot_study

    steps = [0.001, 0.002, 0.005, 0.01]
    rows = [
        StepRow(
            scheme, h, *(c * h**order for _ in range(8)), 1e-3 * h, 2e-3 * h, 0, 0, 0.1 / h, True
        )
        for scheme, c, order in (("jacobi", 1.0, 1), ("jacobi+extrapolation", 10.0, 2))
        for h in steps
    ]
    import matplotlib.pyplot as plt

    made: list = []
    real = plt.subplots
    plt.subplots = lambda *a, **k: made.append(real(*a, **k)) or made[-1]  # keep the figures
    try:
        files = plot_study(rows, tmp_path, "Coupling step study: decrease-5.toml")
    finally:
        plt.subplots = real
    assert sorted(files) == ["error_vs_step.png", "error_vs_wall.png"]
    assert matplotlib.image.imread(files["error_vs_step.png"]).shape[1] > 1000
    fig, axes = made[0]
    assert fig.get_suptitle() == "Coupling step study: decrease-5.toml"
    for ax in axes:
        assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "2", "5", "10"]
        guides = {line.get_label(): line for line in ax.lines if "order" in line.get_label()}
        for order in (1, 2):
            line = guides[f"order {order} (slope {order})"]
            x, y = line.get_xdata(), line.get_ydata()
            assert np.log(y[-1] / y[0]) / np.log(x[-1] / x[0]) == pytest.approx(order)
    _units(fig)


def test_study_plots_put_units_on_their_axes(tmp_path):
    import matplotlib.pyplot as plt

    from hydrocosim.studies.plots import sweep_plots
    from hydrocosim.unit.describe import metric_label

    frame = pd.DataFrame(
        {"status": "complete", "T_w": [1.6, 2.0, 2.4], "speed_max": [1.4, 1.5, 1.6],
         "rotor_amplitude_max": [0.6, 0.7, 0.8]}
    )  # fmt: skip
    seen: list = []
    real = plt.subplots
    plt.subplots = lambda *a, **k: seen.append(real(*a, **k)) or seen[-1]
    try:
        files = sweep_plots(frame, ["T_w"], tmp_path)
    finally:
        plt.subplots = real
    assert list(files) == ["metrics-vs-T_w"]
    axes = seen[0][1]
    assert axes[-1].get_xlabel() == "T_w [s]"
    assert [ax.get_ylabel() for ax in axes] == ["speed_max\n[pu]", "rotor_amplitude_max\n[mm]"]
    assert metric_label("law.1.time") == "law.1.time [s]"
    assert metric_label("head_rise_margin") == "head_rise_margin [fraction of rated]"


def test_the_unbalance_response_says_what_forces_it_in_words():
    from hydrocosim.unit.rotor import rotor_analysis

    fig = rotor_analysis("table1", speeds="0:1:11").plot_unbalance_response()
    title = fig.axes[0].get_title()
    assert "^" not in title and "mass unbalance" in title and "misalignment" in title
    note = " ".join(t.get_text() for t in fig.axes[0].texts)
    assert "mm at 0 pu: the static deflection" in note and "unbalance force vanishes" in note
