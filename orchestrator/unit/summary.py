"""The run summary (``summary.json``) and the machine-readable record of ``--json``.

Which metrics apply follows from the scenario: closure laws (``governor.mode = "law"``) get the
NB/T 10342-2019 verdict on the speed and head maxima of the whole run (those over the law's
window [0, T_close] are reported beside them as ``*_max_law``), the rotor amplitudes over the
window, and no verdict at all (``guarantee_pass = None`` and a ``guarantee_note``) where the run
cannot support one; load steps get the steady, transient and settled rotor amplitudes and the
response time; every run gets the speed/head maxima and the rotor (x1, y1) and runner (x2, y2)
amplitudes. Amplitudes are reported in mm.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from hydrocosim.fmus.physics import turbine
from hydrocosim.fmus.physics.turbine import SurfaceCluster

from . import metrics
from .plant_scenario import WATERWAY
from .scenario import Scenario

UNITS_KEY = "units"
"""Summary and record key of a plant's units' summaries (records), by unit name (in order)."""

SPEED = "Shafting.speed"
OPENING = "GovernorServo.opening"
HEAD = "PenstockTurbine.head"
TANK_LEVEL = "PenstockTurbine.tank_level"
"""The surge tank level [m] (the elastic waterway with ``surge_tank = true``)."""
ROTOR = ("Shafting.x1", "Shafting.y1")
RUNNER = ("Shafting.x2", "Shafting.y2")
MM = 1e3
"""m → mm."""
SETTLE_SECONDS = 5.0
"""The settled amplitude is the maximum over the last 5 s of the run."""

RECORD_KEYS = (
    "case",
    "parameter_set",
    "speed_max",
    "speed_max_time",
    "head_max",
    "head_max_time",
    "rotor_amplitude_max",
    "runner_amplitude_max",
    "settled_amplitude",
    "guarantee_pass",
    "complete",
)
"""Keys of the machine-readable record (contract), in order; extra keys follow."""


def _num(x: float | None) -> float | None:
    """JSON-safe number: nan/inf → None."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _col(frame: pd.DataFrame, name: str) -> np.ndarray | None:
    return frame[name].to_numpy() if name in frame.columns else None


def _amplitudes(
    frame: pd.DataFrame,
    names: tuple[str, str],
    start: float | None,
    stop: float | None,
    prefix: str,
) -> dict[str, float | None]:
    t = frame["time"].to_numpy()
    x, y = _col(frame, names[0]), _col(frame, names[1])
    if x is None or y is None or t.size == 0:
        return {
            f"{prefix}_x_max_mm": None,
            f"{prefix}_y_max_mm": None,
            f"{prefix}_radial_max_mm": None,
        }
    ax, ay, ar = metrics.amplitudes(t, x, y, start, stop)
    return {
        f"{prefix}_x_max_mm": _num(ax * MM),
        f"{prefix}_y_max_mm": _num(ay * MM),
        f"{prefix}_radial_max_mm": _num(ar * MM),
    }


def run_keys(
    frame: pd.DataFrame,
    scenario: Scenario,
    complete: bool,
    error: str | None = None,
    scenario_file: str | None = None,
    end_reason: str | None = None,
) -> dict[str, Any]:
    """The keys of a run that are no metric: the case, its set and formulation, the scenario,
    how the run ended, its span and its coupling (a unit's summary and a plant's begin so)."""
    info = scenario.scenario
    t = frame["time"].to_numpy() if "time" in frame.columns else np.zeros(0)
    return {
        "case": info.case,
        "parameter_set": info.parameter_set,
        "formulation": info.formulation,
        "waterway": scenario.fmus.waterway,
        "turbine": scenario.fmus.turbine,
        "scenario": scenario_file,
        "complete": bool(complete),
        "error": error,
        "end_reason": end_reason,
        "end_time": info.end_time,
        "last_time": float(t[-1]) if t.size else None,
        "step": scenario.coupling.step,  # [s], or "adaptive"
        "scheme": scenario.coupling.scheme,
        "extrapolation": scenario.coupling.extrapolation,
    }


def summarize(
    frame: pd.DataFrame,
    scenario: Scenario,
    complete: bool,
    error: str | None = None,
    scenario_file: str | None = None,
    end_reason: str | None = None,
) -> dict[str, Any]:
    """Every metric that applies to the scenario, as a JSON-ready dict.

    ``end_reason`` says why a complete run ended before ``end_time`` (a stop condition such as
    the unit at standstill)."""
    info = scenario.scenario
    rated = 1.0 if info.formulation == "per-unit" else 0.0
    t = frame["time"].to_numpy() if "time" in frame.columns else np.zeros(0)
    out = run_keys(frame, scenario, complete, error, scenario_file, end_reason)
    start, stop = None, None
    if scenario.is_closure_law:
        stop = scenario.governor.closure_law().closing_time()
        out["closing_time"] = stop
    for key, col in (("speed", SPEED), ("head", HEAD)):
        x = _col(frame, col)
        if x is None or t.size == 0:
            out[f"{key}_max"] = out[f"{key}_max_time"] = None
            continue
        # the guarantee judges the whole transient: maxima over the whole run
        value, when = metrics.peak(t, x)
        out[f"{key}_max"], out[f"{key}_max_time"] = _num(value), _num(when)
        low, low_t = metrics.peak(t, -x)
        out[f"{key}_min"], out[f"{key}_min_time"] = _num(-low), _num(low_t)
        if stop is not None:
            out[f"{key}_max_full"], out[f"{key}_max_full_time"] = _num(value), _num(when)
            law, law_t = metrics.peak(t, x, start, stop)
            out[f"{key}_max_law"], out[f"{key}_max_law_time"] = _num(law), _num(law_t)
    out.update(_amplitudes(frame, ROTOR, start, stop, "rotor"))
    out.update(_amplitudes(frame, RUNNER, start, stop, "runner"))
    out["rotor_amplitude_max"] = out["rotor_radial_max_mm"]
    out["runner_amplitude_max"] = out["runner_radial_max_mm"]
    out["settled_amplitude"] = None
    out["guarantee_pass"] = None
    if scenario.is_closure_law:
        _closure_metrics(out, frame, rated, scenario, complete, end_reason)
    if scenario.is_load_step:
        _load_step_metrics(out, frame, scenario, rated, complete)
    if scenario.parameters.get("surge_tank") is True:
        out.update(surge_tank_metrics(frame))
    for name, (w0, w1) in scenario.metrics.windows.items():
        out.update(_amplitudes(frame, ROTOR, w0, w1, f"window_{name}"))
    from .vibration import critical_passage_keys, vibration_keys

    out.update(vibration_keys(frame, scenario, start, stop))
    out.update(critical_passage_keys(frame, scenario))
    if info.formulation == "deviation":
        out["validity_warnings"] = deviation_validity(frame, scenario.runner())
    out["paper"] = scenario.paper.model_dump(exclude_defaults=True)
    return out


def surge_tank_metrics(frame: pd.DataFrame) -> dict[str, Any]:
    """Upsurge and downsurge of the surge tank level z [m]: the highest and lowest level and
    their times, the rise above and the fall below the initial (steady) level, and a note
    when an extreme lies at the end of the run (the mass oscillation is slower than the run, so
    the true extreme comes later). Empty without a tank level in the results."""
    z, t = _col(frame, TANK_LEVEL), frame["time"].to_numpy()
    if z is None or not z.size:
        return {}
    high, t_high = metrics.peak(t, z)
    low, t_low = metrics.peak(t, -z)
    out: dict[str, Any] = {
        "tank_level_initial": _num(z[0]),
        "tank_level_max": _num(high),
        "tank_level_max_time": _num(t_high),
        "tank_level_min": _num(-low),
        "tank_level_min_time": _num(t_low),
        "tank_upsurge_m": _num(high - z[0]),
        "tank_downsurge_m": _num(z[0] + low),
        "tank_level_note": None,
    }
    ends = [name for name, when in (("upsurge", t_high), ("downsurge", t_low)) if when == t[-1]]
    if ends and t.size > 1:
        out["tank_level_note"] = (
            f"the level is still {'rising' if ends[0] == 'upsurge' else 'falling'} at the end of "
            f"the run (t = {t[-1]:g} s): the {ends[0]} peak comes later"
        )
    return out


def deviation_validity(frame: pd.DataFrame, runner: SurfaceCluster) -> list[str]:
    """Where a deviation-formulation run leaves the range of its linearisation.

    The deviation model (Eq. 8) keeps the turbine coefficients of the rated region; the surface
    cluster (Eq. 2) of ``runner`` changes them where the absolute opening Y = 1 + y (rated =
    full opening) passes its region limits. Returns one message per limit crossed, with the
    time, and one where e_qh falls below half its rated value (empty: valid).
    """
    y = _col(frame, OPENING)
    if y is None or not y.size:
        return []
    t = frame["time"].to_numpy()
    rated_c = turbine.opening_coefficient(runner, 0.0)
    warnings = []
    for limit in sorted(runner.region_limits, reverse=True):
        below = np.nonzero(1.0 + y < limit)[0]
        if below.size:
            i = int(below[0])
            warnings.append(
                f"opening Y = 1 + y = {1.0 + float(y.min()):.3f} falls below the turbine region "
                f"limit {limit} at t = {t[i]:.3f} s: the deviation model keeps the rated-region "
                f"coefficients of Eq. 2 (c = {rated_c}) and extrapolates past it"
            )
    rated_a = turbine.head_flow_coefficient(runner, 0.0)
    a_min = turbine.head_flow_coefficient(runner, float(y.min()))
    if a_min < 0.5 * rated_a:
        i = int(np.argmin(y))
        singular = -runner.e_qh0 / runner.e_qh1 if runner.e_qh1 else math.inf
        warnings.append(
            f"flow-head coefficient e_qh = {runner.e_qh0:g} + {runner.e_qh1:g} y falls to "
            f"{a_min:.4f} at t = {t[i]:.3f} s (rated {rated_a:g}): the head is "
            f"{rated_a / max(a_min, 1e-12):.0f} times as sensitive to flow as at rated, near the "
            f"singularity e_qh = 0 (y = {singular:.4g}) of the deviation model; results there "
            f"depend strongly on the coupling step"
        )
    return warnings


def guarantee_refusal(
    frame: pd.DataFrame,
    scenario: Scenario,
    complete: bool,
    end_reason: str | None,
) -> str | None:
    """Why a closure-law run cannot support a guarantee verdict, or None if it can.

    A verdict needs the whole transient: the run completed (no FMU failure or interrupt), the
    law closes the vanes fully (opening 0) and the run got there, and after that the unit came
    to rest (the standstill stop) or was slowing down with speed and head past their maxima
    at the end of the run."""
    t = frame["time"].to_numpy() if "time" in frame.columns else np.zeros(0)
    x, h = _col(frame, SPEED), _col(frame, HEAD)
    if not complete:
        return "not judged: the run stopped early"
    if x is None or h is None or t.size < 2:
        return "not judged: the run recorded no speed and head"
    law = scenario.governor.closure_law()
    closed = next((ti for ti, yi in zip(law.times, law.openings, strict=True) if yi <= 0.0), None)
    at_rest = end_reason is not None
    if closed is None:
        return (
            "not judged: the vanes did not close within the run (the law ends at opening "
            f"{law.openings[-1]:g} at t = {law.times[-1]:g} s)"
        )
    t_last = float(t[-1])
    if t_last < closed - 1e-9 and not at_rest:
        return (
            f"not judged: the vanes did not close within the run (they close at t = {closed:g} "
            f"s, the run ended at t = {t_last:g} s)"
        )
    if at_rest:
        return None
    if not (x[-1] < x[-2] and x[-1] < float(np.max(x))):
        return (
            "not judged: the unit did not come to rest (the speed is still "
            f"{float(x[-1]):.4g} and not falling at the end of the run, t = {t_last:g} s)"
        )
    if h[-1] >= float(np.max(h)):
        return f"not judged: the head is still rising at the end of the run (t = {t_last:g} s)"
    return None


def _closure_metrics(
    out: dict[str, Any],
    frame: pd.DataFrame,
    rated: float,
    scenario: Scenario,
    complete: bool,
    end_reason: str | None,
) -> None:
    g = scenario.guarantee
    out["speed_rise_limit"], out["head_rise_limit"] = g.speed_rise_limit, g.head_rise_limit
    out["guarantee_resolution"] = g.resolution
    note = guarantee_refusal(frame, scenario, complete, end_reason)
    out["guarantee_note"] = note
    if note is not None or out["speed_max"] is None or out["head_max"] is None:
        return
    speed_rise, head_rise, passed = metrics.guarantee_check(
        out["speed_max"],
        out["head_max"],
        rated,
        g.speed_rise_limit,
        g.head_rise_limit,
        g.resolution,
    )
    strict = metrics.guarantee_check(
        out["speed_max"], out["head_max"], rated, g.speed_rise_limit, g.head_rise_limit, 0.0
    )[2]
    out["speed_rise"], out["head_rise"] = speed_rise, head_rise
    out["speed_rise_rounded"] = metrics.round_half_up(speed_rise, g.resolution)
    out["head_rise_rounded"] = metrics.round_half_up(head_rise, g.resolution)
    out["guarantee_pass"] = passed
    out["guarantee_pass_strict"] = strict
    """Verdict without rounding; differs from ``guarantee_pass`` only for a marginal case."""


def _load_step_metrics(
    out: dict[str, Any], frame: pd.DataFrame, scenario: Scenario, rated: float, complete: bool
) -> None:
    t = frame["time"].to_numpy()
    t_step = scenario.load.changes[0].time
    out["load_change_time"] = t_step
    steady = _amplitudes(frame, ROTOR, None, t_step, "steady")
    step = _amplitudes(frame, ROTOR, t_step, None, "step")
    out.update(steady)
    out.update(step)
    if complete and t.size:
        s0, s1 = metrics.settled_window(t, SETTLE_SECONDS)
        settled = _amplitudes(frame, ROTOR, s0, s1, "settled")
        out.update(settled)
        out["settled_amplitude"] = settled["settled_radial_max_mm"]
        for axis in ("x", "y", "radial"):
            ref, val = steady[f"steady_{axis}_max_mm"], settled[f"settled_{axis}_max_mm"]
            out[f"settled_change_{axis}"] = (
                _num(metrics.relative_change(val, ref))
                if ref is not None and val is not None
                else None
            )
    x = _col(frame, SPEED)
    if x is not None and t.size:
        before = x[t < t_step]
        reference = float(before[-1]) if before.size else rated
        out["response_time"] = _num(metrics.response_time(t, x, t_step, reference, 0.02))
        out["response_time_1pct"] = _num(metrics.response_time(t, x, t_step, reference, 0.01))


INTERNAL_KEYS = frozenset({"out_dir", "bad_input"})
"""Keys a suite adds to a summary for its own use (where the files went), not metrics."""


def record(summary: dict[str, Any]) -> dict[str, Any]:
    """The machine-readable record of ``--json``: the contract keys (:data:`RECORD_KEYS`), then
    scenario and error, then every other metric of the summary (numbers, texts and lists of
    them: the critical passage times, the validity warnings) and the paper's values
    (``paper``), so that the tables of a suite can be made from its records alone
    (``docs/results.md`` is)."""
    rec = {k: summary.get(k) for k in RECORD_KEYS}
    rec["scenario"] = summary.get("scenario")
    rec["error"] = summary.get("error")
    for key, value in summary.items():
        if key in rec or key in INTERNAL_KEYS:
            continue
        if value is None or isinstance(value, bool | int | float | str):
            rec[key] = value
        elif isinstance(value, list) and all(isinstance(v, int | float | str) for v in value):
            rec[key] = list(value)  # critical passage times, validity warnings
    rec["paper"] = dict(summary.get("paper") or {})
    if summary.get("units"):  # a plant: its units' records and the Waterway (docs/plant.md)
        rec.update(plant_record(summary, record))
    return rec


def plant_record(summary: dict[str, Any], unit_record) -> dict[str, Any]:
    """The ``--json`` additions of a plant's record: the formulation, the units' records
    (``unit``, their governor ``mode``, speed and head minima besides the unit keys) and the
    Waterway's metrics."""
    units = []
    for name, u in summary[UNITS_KEY].items():
        rec = {"unit": name, **unit_record(u)}
        rec["mode"] = "law" if u.get("closing_time") is not None else "pid"
        rec["speed_min"], rec["head_min"] = u.get("speed_min"), u.get("head_min")
        units.append(rec)
    return {
        "formulation": summary.get("formulation"),
        UNITS_KEY: units,
        WATERWAY: summary.get(WATERWAY),
    }
