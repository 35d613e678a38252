"""The suite's comparison tables (``hydrocosim suite``): the closure-law cases beside the
paper's values, the load cases, the rejection windows and the two waterways side by side, from
the runs' summaries, and their fixed-width text."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from .metrics import round_half_up


def _pct(sim: float | None, ref: float | None) -> float | None:
    if sim is None or ref is None or ref == 0:
        return None
    return 100.0 * (sim - ref) / ref


def _verdict(v: bool | None) -> str:
    return "-" if v is None else ("pass" if v else "FAIL")


def closure_table(summaries: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Closure-law cases: simulated maxima beside the paper's, errors in %, verdicts."""
    rows = []
    for s in summaries:
        if s.get("closing_time") is None:
            continue
        p = s.get("paper", {})
        rows.append(
            {
                "case": s["case"],
                "set": s["parameter_set"],
                "X_max": s.get("speed_max"),
                "X_paper": p.get("speed_max"),
                "dX_%": _pct(s.get("speed_max"), p.get("speed_max")),
                "t_X": s.get("speed_max_time"),
                "t_X_paper": p.get("speed_max_time"),
                "H_max": s.get("head_max"),
                "H_paper": p.get("head_max"),
                "dH_%": _pct(s.get("head_max"), p.get("head_max")),
                "t_H": s.get("head_max_time"),
                "t_H_paper": p.get("head_max_time"),
                "x1_mm": s.get("rotor_x_max_mm"),
                "x1_paper": p.get("rotor_x_max_mm"),
                "y1_mm": s.get("rotor_y_max_mm"),
                "y1_paper": p.get("rotor_y_max_mm"),
                "r2_mm": s.get("runner_radial_max_mm"),
                "verdict": _verdict(s.get("guarantee_pass")),
                "verdict_paper": _verdict(p.get("guarantee_pass")),
                "complete": s.get("complete"),
            }
        )
    return pd.DataFrame(rows)


def load_table(summaries: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Steady and load-step cases: rotor amplitudes [mm] beside the paper's."""
    rows = []
    for s in summaries:
        if s.get("closing_time") is not None or s.get("case") is None or "paper" not in s:
            continue
        if s.get("units"):  # a plant: its own table (plant_table)
            continue
        if s.get("bad_input"):
            continue
        p = s.get("paper", {})
        sc = s.get("settled_change_x")
        rows.append(
            {
                "case": s["case"],
                "file": Path(s["scenario"]).stem if s.get("scenario") else None,
                "set": s["parameter_set"],
                "x1_max_mm": s.get("rotor_x_max_mm"),
                "x1_paper": p.get("rotor_x_max_mm"),
                "y1_max_mm": s.get("rotor_y_max_mm"),
                "y1_paper": p.get("rotor_y_max_mm"),
                "settled_x1_mm": s.get("settled_x_max_mm"),
                "settled_paper": p.get("settled_x_mm"),
                "settled_dx_%": None if sc is None else 100.0 * sc,
                "settled_dx_paper_%": (
                    None if p.get("settled_change_x") is None else 100.0 * p["settled_change_x"]
                ),
                "t_resp": s.get("response_time"),
                "t_resp_paper": p.get("response_time"),
                "complete": s.get("complete"),
            }
        )
    return pd.DataFrame(rows)


def window_table(summaries: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Cases with ``[metrics] windows`` (the Fig. 3 rejections): rotor amplitudes [mm] per
    window in x and y, beside the paper's steady values, and the validity verdict."""
    rows = []
    for s in summaries:
        names = [
            k[len("window_") : -len("_x_max_mm")]
            for k in s
            if k.startswith("window_") and k.endswith("_x_max_mm")
        ]
        if not names:
            continue
        p = s.get("paper", {})
        row: dict[str, Any] = {"case": s["case"], "set": s["parameter_set"]}
        for n in names:
            row[f"{n}_x"] = s.get(f"window_{n}_x_max_mm")
            row[f"{n}_y"] = s.get(f"window_{n}_y_max_mm")
        row["steady_x_paper"] = p.get("steady_x_mm")
        row["steady_y_paper"] = p.get("steady_y_mm")
        warnings = s.get("validity_warnings") or []
        row["valid"] = "yes" if not warnings else f"no ({len(warnings)} limit"
        if warnings:
            row["valid"] += "s)" if len(warnings) > 1 else ")"
        row["complete"] = s.get("complete")
        rows.append(row)
    return pd.DataFrame(rows)


ELASTIC_SUFFIX = "-elastic"
"""Parameter sets named ``<set>-elastic`` are ``<set>`` for the elastic waterway's files."""


def _rises(s: dict[str, Any]) -> tuple[float | None, float | None]:
    """(speed rise, head rise) of a summary [pu]: maximum minus rated (over the whole run, as
    the guarantee judges it)."""
    rated = 1.0 if s.get("formulation") == "per-unit" else 0.0
    x, h = s.get("speed_max"), s.get("head_max")
    return (None if x is None else x - rated), (None if h is None else h - rated)


def waterway_table(summaries: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Rigid against elastic waterway per case, for every case run with both: speed and head
    rise [% of rated], their differences [percentage points], which differences reach the
    guarantee's resolution (whole percent by default: ``difference_exceeds_resolution``), and
    which rises differ once rounded to it (``rounded_rises_differ``: the verdict's own view).
    Empty unless both waterways were run.

    A case is the same in both if its case id and formulation agree and its parameter set is
    the same up to the suffix ``-elastic`` (``fit5`` and ``fit5-elastic``)."""
    pairs: dict[tuple[str, str, str], dict[str, dict[str, Any]]] = {}
    for s in summaries:
        if s.get("bad_input") or s.get("case") is None or s.get("parameter_set") is None:
            continue
        base = str(s["parameter_set"]).removesuffix(ELASTIC_SUFFIX)
        key = (str(s["case"]), str(s.get("formulation")), base)
        pairs.setdefault(key, {})[s.get("waterway") or "rigid"] = s
    rows = []
    for (case, _, base), by_way in pairs.items():
        if "rigid" not in by_way or "elastic" not in by_way:
            continue
        r, e = by_way["rigid"], by_way["elastic"]
        (xr, hr), (xe, he) = _rises(r), _rises(e)
        res = r.get("guarantee_resolution") or 0.01
        exceeds, rounded = [], []
        for name, a, b in (("speed", xr, xe), ("head", hr, he)):
            if a is None or b is None:
                continue
            if abs(b - a) >= res:
                exceeds.append(name)
            # rounded as the verdict rounds: half up, in decimal (metrics.round_half_up)
            if round_half_up(a, res) != round_half_up(b, res):
                rounded.append(name)
        rows.append(
            {
                "case": case,
                "set": base,
                "speed_rise_rigid_%": None if xr is None else 100.0 * xr,
                "speed_rise_elastic_%": None if xe is None else 100.0 * xe,
                "d_speed_pp": None if xr is None or xe is None else 100.0 * (xe - xr),
                "head_rise_rigid_%": None if hr is None else 100.0 * hr,
                "head_rise_elastic_%": None if he is None else 100.0 * he,
                "d_head_pp": None if hr is None or he is None else 100.0 * (he - hr),
                "resolution_%": 100.0 * res,
                "difference_exceeds_resolution": ", ".join(exceeds) or "no",
                "rounded_rises_differ": ", ".join(rounded) or "no",
                "verdict_rigid": _verdict(r.get("guarantee_pass")),
                "verdict_elastic": _verdict(e.get("guarantee_pass")),
                "complete": bool(r.get("complete")) and bool(e.get("complete")),
            }
        )
    return pd.DataFrame(rows)


def format_table(frame: pd.DataFrame) -> str:
    """Fixed-width text of a suite table (blank for missing values)."""
    if frame.empty:
        return "(none)"

    def fmt(v: Any) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return ""
        if isinstance(v, float):
            return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.3e}"
        return str(v)

    return frame.astype(object).map(fmt).to_string(index=False)
