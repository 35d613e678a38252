"""The summary of a plant's run (``summary.json``), its ``--json`` record, its plots and the
suite table of plants (docs/plant.md).

Each unit is summarised as a unit alone (:func:`~hydrocosim.unit.summary.summarize` on its
columns without the prefix, with its own scenario): maxima, amplitudes, the guarantee verdict
of a closure law, the response of a load step. The Waterway adds the surge tank's upsurge and
downsurge (the highest and lowest level above and below its level at the start, with their
times) and the manifold head's extremes. The plant's record keeps the contract keys of a
unit's record, taken over the units (the largest maxima, every unit's verdict), and lists the
units' records and the Waterway's metrics.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from . import metrics
from .plant_scenario import WATERWAY, PlantScenario
from .summary import UNITS_KEY, _num, run_keys, summarize

WATERWAY_COLUMNS = ("tank_level", "manifold_head", "tunnel_flow", "tank_flow", "outflow")


def unit_frame(frame: pd.DataFrame, prefix: str) -> pd.DataFrame:
    """The columns of unit ``prefix`` without the prefix (``unit1.Shafting.speed`` ->
    ``Shafting.speed``), after ``time``."""
    head = prefix + "."
    columns = {c: c[len(head) :] for c in frame.columns if c.startswith(head)}
    return frame[["time", *columns]].rename(columns=columns)


def waterway_metrics(frame: pd.DataFrame) -> dict[str, Any]:
    """The Waterway's metrics: the surge tank's level at the start, its highest and lowest
    level [m] with their times, the upsurge and downsurge [m] above and below the start (a
    note where an extreme lies at the end of the run: the mass oscillation is slower than the
    run), the manifold head's extremes [pu] and the tunnel flow's [m^3/s]."""
    t = frame["time"].to_numpy()
    out: dict[str, Any] = {}
    column = f"{WATERWAY}.tank_level"
    if column not in frame.columns or not t.size:
        return out
    z = frame[column].to_numpy()
    high, t_high = metrics.peak(t, z)
    low, t_low = metrics.peak(t, -z)
    out.update(
        tank_level_initial=_num(z[0]),
        tank_level_max=_num(high),
        tank_level_max_time=_num(t_high),
        tank_level_min=_num(-low),
        tank_level_min_time=_num(t_low),
        tank_upsurge_m=_num(high - z[0]),
        tank_downsurge_m=_num(z[0] + low),
        tank_level_note=None,
    )
    ends = [name for name, when in (("upsurge", t_high), ("downsurge", t_low)) if when == t[-1]]
    if ends and t.size > 1:
        out["tank_level_note"] = (
            f"the level is still {'rising' if ends[0] == 'upsurge' else 'falling'} at the end of "
            f"the run (t = {t[-1]:g} s): the {ends[0]} peak comes later"
        )
    for name in ("manifold_head", "tunnel_flow"):
        col = f"{WATERWAY}.{name}"
        if col in frame.columns:
            x = frame[col].to_numpy()
            value, when = metrics.peak(t, x)
            lowest, lowest_t = metrics.peak(t, -x)
            out[f"{name}_max"], out[f"{name}_max_time"] = _num(value), _num(when)
            out[f"{name}_min"], out[f"{name}_min_time"] = _num(-lowest), _num(lowest_t)
    return out


def _largest(units: Sequence[dict[str, Any]], key: str) -> tuple[float | None, float | None]:
    values = [(u[key], u.get(f"{key}_time")) for u in units if u.get(key) is not None]
    if not values:
        return None, None
    return max(values, key=lambda v: v[0])


def _plant_verdict(units: Sequence[dict[str, Any]]) -> bool | None:
    """Every closure-law unit's guarantee verdict: None where none has one or one cannot be
    judged."""
    judged = [u for u in units if u.get("closing_time") is not None]
    if not judged or any(u.get("guarantee_pass") is None for u in judged):
        return None
    return all(u["guarantee_pass"] for u in judged)


def summarize_plant(
    frame: pd.DataFrame,
    scenario: PlantScenario,
    complete: bool,
    error: str | None = None,
    scenario_file: str | None = None,
    end_reason: str | None = None,
) -> dict[str, Any]:
    """The plant's summary: every unit's (:func:`~hydrocosim.unit.summary.summarize`; a stop
    at standstill counts for the unit that stood still), the Waterway's metrics and the
    contract keys over the units."""
    units: dict[str, dict[str, Any]] = {}
    for name, unit in zip(scenario.unit_names, scenario.unit_scenarios(), strict=True):
        own_stop = end_reason if end_reason and f"{name}." in end_reason else None
        part = unit_frame(frame, name) if "time" in frame.columns else frame
        summary = summarize(part, unit, complete, error, scenario_file, own_stop)
        summary["unit"] = name
        units[name] = summary
    listed = list(units.values())
    out = run_keys(frame, scenario, complete, error, scenario_file, end_reason)
    out.update(
        {
            "plant": {
                "units": len(listed),
                "tunnel": scenario.waterway.tunnel if scenario.waterway else None,
                "surge_tank": scenario.waterway.surge_tank if scenario.waterway else None,
            },
        }
    )
    for key in ("speed_max", "head_max", "rotor_amplitude_max", "runner_amplitude_max"):
        value, when = _largest(listed, key)
        out[key] = value
        if key.endswith("_max") and not key.endswith("amplitude_max"):
            out[f"{key}_time"] = when
    out["settled_amplitude"] = None
    out["guarantee_pass"] = _plant_verdict(listed)
    out[WATERWAY] = waterway_metrics(frame) if scenario.waterway is not None else None
    out[UNITS_KEY] = units
    out["paper"] = scenario.paper.model_dump(exclude_defaults=True)
    return out


def plant_table(records: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """The suite table of plants from ``--json`` records (:func:`~hydrocosim.unit.summary.record`
    of each run): one row per unit of every plant, with the plant's surge-tank metrics; keyed
    by ``scenario`` and ``unit`` (other tables join on them). Empty without plants."""
    rows = []
    for rec in records:
        units = rec.get(UNITS_KEY)
        if not units:
            continue
        tank = rec.get(WATERWAY) or {}
        rated = 1.0 if rec.get("formulation") == "per-unit" else 0.0
        for u in units:
            speed_min = u.get("speed_min")
            rows.append(
                {
                    "scenario": rec.get("scenario"),
                    "case": rec.get("case"),
                    "units": len(units),
                    "unit": u.get("unit"),
                    "mode": u.get("mode"),
                    "speed_rise_%": None
                    if u.get("speed_max") is None
                    else 100.0 * (u["speed_max"] - rated),
                    "speed_drop_%": None if speed_min is None else 100.0 * (rated - speed_min),
                    "head_rise_%": None
                    if u.get("head_max") is None
                    else 100.0 * (u["head_max"] - rated),
                    "rotor_mm": u.get("rotor_amplitude_max"),
                    "verdict": u.get("guarantee_pass"),
                    "upsurge_m": tank.get("tank_upsurge_m"),
                    "t_upsurge": tank.get("tank_level_max_time"),
                    "downsurge_m": tank.get("tank_downsurge_m"),
                    "t_downsurge": tank.get("tank_level_min_time"),
                    "complete": rec.get("complete"),
                }
            )
    return pd.DataFrame(rows)


def format_plant_summary(summary: dict[str, Any], format_unit) -> str:
    """Human-readable lines of a plant's summary: the plant, then each unit's lines as
    ``format_unit`` writes a unit's (indented), then the Waterway's surges."""
    s = summary
    state = "complete" if s["complete"] else f"INCOMPLETE: {s.get('error')}"
    if s.get("end_reason"):
        state += f", ended early: {s['end_reason']}"
    lines = [
        f"plant {s['case']} ({s['parameter_set']}, {s['formulation']}, "
        f"{len(s[UNITS_KEY])} units): {state}"
    ]
    for name, unit in s[UNITS_KEY].items():
        body = format_unit({**unit, "complete": True, "end_reason": None}).splitlines()[1:]
        lines.append(f"  {name}:")
        lines += [f"  {line}" for line in body]
    w = s.get(WATERWAY)
    if w:

        def f(key: str, spec: str = ".3f") -> str:
            return "n/a" if w.get(key) is None else format(w[key], spec)

        lines.append(
            f"  waterway: tank level {f('tank_level_initial', '.2f')} m at the start, upsurge "
            f"{f('tank_upsurge_m')} m at {f('tank_level_max_time', '.2f')} s, downsurge "
            f"{f('tank_downsurge_m')} m at {f('tank_level_min_time', '.2f')} s; manifold head "
            f"{f('manifold_head_min', '.4f')} ... {f('manifold_head_max', '.4f')}"
        )
        if w.get("tank_level_note"):
            lines.append(f"  waterway: {w['tank_level_note']}")
    return "\n".join(lines)


def save_plant_plots(
    frame: pd.DataFrame, scenario: PlantScenario, out_dir: Path
) -> dict[str, Path]:
    """Every unit's plots (``<unit>-timeseries.png``, ...) and the Waterway's
    (``waterway.png``: tank level, manifold head, flows)."""
    from .figures import save_figure
    from .plotting import save_run_plots

    files: dict[str, Path] = {}
    for name, unit in zip(scenario.unit_names, scenario.unit_scenarios(), strict=True):
        files.update(save_run_plots(unit_frame(frame, name), unit, out_dir, prefix=f"{name}-"))
    if scenario.waterway is not None and f"{WATERWAY}.tank_level" in frame.columns:
        title = f"case {scenario.scenario.case}: waterway of {scenario.outlets} units"
        files["plot_waterway"] = save_figure(
            plot_waterway(frame, title), Path(out_dir) / "waterway.png"
        )
    return files


def plot_waterway(frame: pd.DataFrame, title: str = "") -> Figure:
    """The Waterway over time: tank level [m], manifold head [pu], tunnel, tank and outflow
    [m^3/s]."""
    from .figures import figure as _figure

    fig, axes = _figure(None, 3, 1, (8.0, 6.0))
    t = frame["time"].to_numpy()
    axes[0].plot(t, frame[f"{WATERWAY}.tank_level"].to_numpy(), lw=1.0)
    axes[0].set_ylabel("tank level [m]")
    axes[1].plot(t, frame[f"{WATERWAY}.manifold_head"].to_numpy(), lw=1.0)
    axes[1].set_ylabel("manifold head [pu]")
    for name in WATERWAY_COLUMNS[2:]:
        col = f"{WATERWAY}.{name}"
        if col in frame.columns:
            axes[2].plot(t, frame[col].to_numpy(), lw=1.0, label=name.replace("_", " "))
    axes[2].set_ylabel("flow [m$^3$/s]")
    axes[2].legend(loc="best", fontsize="small")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    return fig
