"""The tables of the paper's cases (docs/results.md), of rigid against elastic
(docs/elastic.md) and of the rotordynamics (docs/rotordynamics.md)."""

from __future__ import annotations

from typing import Any

from . import beside, markdown, num, pct, pick, table, verdict


# -- the paper's cases (docs/results.md) ------------------------------------------------------
@table("closure-fit5", "suite.json")
def closure_fit5(suite: list[dict[str, Any]]) -> str:
    rows = [
        (
            r["case"],
            beside(r["speed_max"], r["paper"].get("speed_max")),
            beside(r["speed_max_time"], r["paper"].get("speed_max_time"), ".2f"),
            beside(r["head_max"], r["paper"].get("head_max")),
            num(r["head_max_time"], ".1f"),
            f"{verdict(r)} ({verdict({'guarantee_pass': r['paper'].get('guarantee_pass')})})",
        )
        for r in pick(suite, "closure/fit5")
    ]
    header = (
        "case",
        "X_max (paper)",
        "t [s] (paper)",
        "H_max (paper)",
        "t [s]",
        "NB/T 10342 (paper)",
    )
    return markdown(header, rows)


@table("closure-fit5-agreement", "suite.json")
def closure_agreement(suite: list[dict[str, Any]]) -> str:
    fit5, table1 = pick(suite, "closure/fit5"), pick(suite, "closure/table1")
    errors = [
        abs(r[k] - r["paper"][k]) / r["paper"][k]
        for r in fit5
        for k in ("speed_max", "head_max")
        if r.get(k) is not None and r["paper"].get(k)
    ]
    agree = [r for r in fit5 if r.get("guarantee_pass") == r["paper"].get("guarantee_pass")]
    passed = [r["case"] for r in fit5 if r.get("guarantee_pass")]
    marginal = [r for r in fit5 if verdict(r) == "pass, marginal"]
    lines = [
        f"All {len(errors)} maxima agree with the paper within {100 * max(errors):.1f} %. The "
        f"guarantee verdict agrees with the paper's for {len(agree)} of the {len(fit5)} laws; "
        f"it passes {', '.join(passed)}."
    ]
    for r in marginal:
        lines.append(
            f"Case {r['case']} is marginal: its head rise is {pct(r.get('head_rise'))} %, which "
            "passes at the whole-percent resolution in which the standard and the paper state it "
            "and fails a strict comparison (`summary.json` has both verdicts)."
        )
    by_case = {r["case"]: r for r in table1}
    pairs = [(r, by_case[r["case"]]) for r in fit5 if r["case"] in by_case]
    if pairs:
        dx = [100 * (a["speed_max"] - b["speed_max"]) / a["speed_max"] for a, b in pairs]
        dh = [100 * (a["head_max"] - b["head_max"]) / a["head_max"] for a, b in pairs]
        lines.append(
            f"With `table1` the same laws give {min(dx):.0f}–{max(dx):.0f} % lower speed maxima "
            f"and {min(dh):.0f}–{max(dh):.0f} % lower head maxima than with `fit5`."
        )
    return "\n".join(lines)


@table("load-steps", "suite.json")
def load_steps(suite: list[dict[str, Any]]) -> str:
    rows = []
    for r in pick(suite, "load"):
        if r.get("load_change_time") is None:
            continue
        p = r["paper"]
        change = r.get("settled_change_x")
        ref = p.get("settled_change_x")
        rows.append(
            (
                r["case"],
                beside(r.get("steady_x_max_mm"), p.get("steady_x_mm")),
                beside(r.get("step_x_max_mm"), p.get("rotor_x_max_mm"))
                if r.get("step_x_max_mm") is not None and p.get("rotor_x_max_mm") is not None
                else num(r.get("step_x_max_mm")),
                beside(r.get("settled_x_max_mm"), p.get("settled_x_mm")),
                f"{100 * change:+.1f} %" + (f" ({100 * ref:+.1f} %)" if ref is not None else "")
                if change is not None
                else "",
            )
        )
    header = (
        "case",
        "steady",
        "max after the step (paper)",
        "settled (paper)",
        "settled change (paper)",
    )
    return markdown(header, rows)


@table("rejections", "suite.json")
def rejections(suite: list[dict[str, Any]]) -> str:
    rows = []
    for r in pick(suite, "verification"):
        windows = [
            f"{num(r.get(f'window_{w}_x_max_mm'))} / {num(r.get(f'window_{w}_y_max_mm'))}"
            for w in ("before", "during", "after")
        ]
        warnings = r.get("validity_warnings") or []
        n = len(warnings)
        rows.append((r["case"], *windows, "yes" if not n else f"no: {n} limit{'s' * (n > 1)}"))
    header = ("case", "before: x1 / y1 [mm]", "during", "after", "within the deviation model")
    return markdown(header, rows)


# -- rigid against elastic (docs/elastic.md) --------------------------------------------------
def _rises(r: dict[str, Any]) -> tuple[float, float]:
    rated = 1.0 if r.get("formulation") == "per-unit" else 0.0
    return 100 * (r["speed_max"] - rated), 100 * (r["head_max"] - rated)


def _resolution_flag(d: float) -> str:
    return "head" if abs(d) >= 1.0 else "no"


def _waterway_rows(rigid, rough, smooth, closure: bool) -> list[tuple]:
    by = [{r["case"]: r for r in group} for group in (rough, smooth)]
    rows = []
    for r in rigid:
        if r["case"] not in by[0] or r["case"] not in by[1]:
            continue
        e, f0 = by[0][r["case"]], by[1][r["case"]]
        (xr, hr), (xe, he), (x0, h0) = _rises(r), _rises(e), _rises(f0)
        if closure:
            rows.append(
                (
                    r["case"], f"{xr:.2f}", f"{x0:.2f}", f"{xe:.2f}", f"{hr:.2f}", f"{h0:.2f}",
                    f"{he:.2f}", f"{h0 - hr:.2f}", f"{he - hr:.2f}", _resolution_flag(h0 - hr),
                    _resolution_flag(he - hr), verdict(r).replace("fail", "FAIL"),
                    verdict(f0).replace("fail", "FAIL"), verdict(e).replace("fail", "FAIL"),
                )
            )  # fmt: skip
        else:
            rows.append(
                (
                    r["case"], f"{hr:.2f}", f"{h0:.2f}", f"{he:.2f}", f"{h0 - hr:+.2f}",
                    f"{xr:.2f}", f"{xe:.2f}",
                )
            )  # fmt: skip
    return rows


@table("waterways-closure", "suite.json", "suite-elastic-f0.json")
def waterways_closure(suite: list[dict[str, Any]], smooth: list[dict[str, Any]]) -> str:
    rows = _waterway_rows(
        pick(suite, "closure/fit5"),
        pick(suite, "elastic/closure"),
        pick(smooth, "elastic/closure"),
        True,
    )
    header = (
        "case", "speed rise rigid %", "elastic, f = 0", "elastic, f = 0.012", "head rise rigid %",
        "elastic, f = 0", "elastic, f = 0.012", "Δhead pp, f = 0", "Δhead pp, f = 0.012",
        "Δ ≥ 1 %, f = 0", "Δ ≥ 1 %, f = 0.012", "verdict rigid", "elastic, f = 0",
        "elastic, f = 0.012",
    )  # fmt: skip
    return markdown(header, rows)


@table("waterways-load", "suite.json", "suite-elastic-f0.json")
def waterways_load(suite: list[dict[str, Any]], smooth: list[dict[str, Any]]) -> str:
    rigid = [r for r in pick(suite, "load") if r.get("load_change_time") is not None]
    rows = _waterway_rows(rigid, pick(suite, "elastic/load"), pick(smooth, "elastic/load"), False)
    header = (
        "case", "head rise rigid %", "elastic, f = 0", "elastic, f = 0.012", "Δhead pp, f = 0",
        "speed rise rigid %", "elastic %",
    )  # fmt: skip
    return markdown(header, rows)


@table("waterways-summary", "suite.json", "suite-elastic-f0.json")
def waterways_summary(suite: list[dict[str, Any]], smooth: list[dict[str, Any]]) -> str:
    rigid = {r["case"]: r for r in pick(suite, "closure/fit5")}
    rough = {r["case"]: r for r in pick(suite, "elastic/closure")}
    f0 = {r["case"]: r for r in pick(smooth, "elastic/closure")}
    cases = [c for c in rigid if c in rough and c in f0]

    def spread(by: dict[str, dict[str, Any]], k: int) -> tuple[float, float]:
        d = [_rises(by[c])[k] - _rises(rigid[c])[k] for c in cases]
        return min(d), max(d)

    (h0a, h0b), (x0a, x0b) = spread(f0, 1), spread(f0, 0)
    (ha, hb), flips = spread(rough, 1), [c for c in cases if verdict(rough[c]) != verdict(rigid[c])]
    over = [c for c in cases if _rises(rough[c])[1] - _rises(rigid[c])[1] >= 1.0]
    text = (
        f"elasticity alone raises the head rise by {h0a:.2f}–{h0b:.2f} points and the speed rise "
        f"by {x0a:.2f}–{x0b:.2f} points; with friction the head rise grows by {ha:.2f}–{hb:.2f} "
        f"points, by the resolution or more for {', '.join(over) or 'none'}"
    )
    for c in flips:
        text += (
            f"; case {c}'s verdict turns from {verdict(rigid[c])} "
            f"({pct(rigid[c].get('head_rise'))} %) to {verdict(rough[c])} "
            f"({pct(rough[c].get('head_rise'))} %)"
        )
    return text[0].upper() + text[1:] + "."


@table("surge-tank", "suite.json")
def surge_tank(suite: list[dict[str, Any]]) -> str:
    tanks = pick(suite, "elastic/surge-tank")
    reservoir = {r["case"]: r for r in pick(suite, "elastic/closure") + pick(suite, "elastic/load")}
    rows = []
    for r in tanks:
        base = reservoir.get(str(r["case"]).removesuffix("-tank").removesuffix("-throttled"))
        rows.append(
            (
                r["case"],
                f"{_rises(r)[1]:.2f}",
                "" if base is None else f"{_rises(base)[1]:.2f}",
                num(r.get("tank_upsurge_m"), ".2f"),
                num(r.get("tank_level_max_time"), ".2f"),
                r.get("tank_level_note") or "",
            )
        )
    header = (
        "case", "head rise %", "from a reservoir %", "upsurge [m]", "at t [s]", "note",
    )  # fmt: skip
    return markdown(header, rows)


# -- rotordynamics (docs/rotordynamics.md) ----------------------------------------------------
NEAR_CRITICAL = 1.05
"""A closure law "reaches the critical speed within [0, T_close]" when the speed at its window
maximum is at most this multiple of the critical speed."""


def _resonant(r: dict[str, Any]) -> bool:
    critical, speed = r.get("critical_speed_pu"), r.get("rotor_peak_speed_pu")
    return critical is not None and speed is not None and speed <= NEAR_CRITICAL * critical


@table("closure-passages", "suite.json")
def closure_passages(suite: list[dict[str, Any]]) -> str:
    rows = []
    for r in pick(suite, "closure/fit5"):
        passages = r.get("critical_passage_times") or []
        passage = passages[0] if passages else None
        mark = (lambda s: f"**{s}**") if _resonant(r) else (lambda s: s)
        rows.append(
            (
                mark(r["case"]),
                num(r["closing_time"], "g"),
                mark(num(passage, ".2f")),
                f"{mark(num(r['rotor_radial_max_mm']))} at {num(r['rotor_peak_time'], '.2f')}, "
                f"{num(r['rotor_peak_speed_pu'], '.2f')}",
                f"{num(r.get('rotor_radial_max_full_mm'))} at "
                f"{num(r.get('rotor_peak_full_time'), '.2f')}, "
                f"{num(r.get('rotor_peak_full_speed_pu'), '.3f')}",
            )
        )
    header = (
        "case (fit5)", "T_close [s]", "passage [s]", "max [0, T_close] [mm] at t [s], X",
        "max over the run [mm] at t [s], X",
    )  # fmt: skip
    return markdown(header, rows)


@table("closure-passages-summary", "suite.json")
def closure_passages_summary(suite: list[dict[str, Any]]) -> str:
    runs = [r for r in pick(suite, "closure/fit5") if r.get("critical_passage_times")]
    early = [r for r in runs if _resonant(r)]
    late = [r for r in runs if r not in early]

    def span(values: list[float], spec: str = ".2f") -> str:
        lo, hi = min(values), max(values)
        return f"{lo:{spec}}" if f"{lo:{spec}}" == f"{hi:{spec}}" else f"{lo:{spec}}–{hi:{spec}}"

    delay = [r["rotor_peak_full_time"] - r["critical_passage_times"][0] for r in runs]
    ratio = [r["rotor_peak_full_speed_pu"] / r["critical_speed_pu"] for r in runs]
    lines = [
        f"* Cases {', '.join(r['case'] for r in early)} reach the critical speed "
        f"({runs[0]['critical_speed_pu']:.3f} pu; within {100 * (NEAR_CRITICAL - 1):.0f} %) by "
        "T_close (the bold rows): their maximum over "
        f"[0, T_close] is the resonance, {span([r['rotor_radial_max_mm'] for r in early], '.1f')} "
        f"mm against {span([r['rotor_radial_max_mm'] for r in late])} mm for the "
        f"{len(late)} others, whose window maximum lies in the overspeed or just before the "
        "passage.",
        "* The run-downs are fast: the amplitude does not peak at the critical speed but "
        f"**{span(delay)} s after the passage, at {span([100 * x for x in ratio], '.0f')} % of "
        f"the critical speed**, with {span([r['rotor_radial_max_full_mm'] for r in runs])} mm in "
        "every case.",
    ]
    return "\n".join(lines)


@table("rotor-results", "rotor-table1.json")
def rotor_results(rotor: dict[str, Any]) -> str:
    rows = [(k, v) for k, v in _rotor_quantities(rotor)]
    return markdown(("quantity", "value"), rows)


def _rotor_quantities(rotor: dict[str, Any]) -> list[tuple[str, str]]:
    out = []
    for c in sorted(rotor.get("critical_speeds", []), key=lambda c: c["whirl"] != "forward"):
        out.append(
            (
                f"{c['whirl']} critical speed",
                f"{c['speed_pu']:.4f} pu = {c['omega_rad_s']:.3f} rad/s = {c['rpm']:.2f} r/min "
                f"({c['frequency_hz']:.3f} Hz), log decrement {c['log_decrement']:.3f}",
            )
        )
    onset = rotor.get("instability_onset_pu")
    lo, hi = rotor["speeds_pu"][:2]
    out.append(
        (
            "instability onset",
            f"{onset:.4f} pu"
            if onset is not None
            else f"none over {lo:g}–{hi:g} pu; the smallest log decrement is "
            f"{rotor['min_log_decrement']:.3f} (at {rotor['min_log_decrement_speed_pu']:g} pu)",
        )
    )
    r = rotor["rated"]
    out.append(
        (
            "rated eigenvalues",
            f"forward {r['fw_real_1_s']:.4f} ± {r['fw_frequency_rad_s']:.4f}j "
            f"(δ = {r['fw_log_decrement']:.3f}, ζ = {r['fw_damping_ratio']:.3f}), backward "
            f"{r['bw_real_1_s']:.4f} ± {r['bw_frequency_rad_s']:.4f}j "
            f"(δ = {r['bw_log_decrement']:.3f})",
        )
    )
    out.append(
        (
            "rated 1× response",
            f"rotor {r['rotor_amplitude_mm']:.4f} mm (1× amplitude), max \\|x1\\| "
            f"{rotor['rated_rotor_x_max_mm']:.4f} mm with the static offset; runner "
            f"{r['runner_amplitude_mm']:.4f} mm",
        )
    )
    out.append(
        (
            f"steady resonance, hydraulics {rotor['hydraulics']}",
            f"{rotor['unbalance_peak_rotor_mm']:.1f} mm at "
            f"{rotor['unbalance_peak_speed_pu']:.4f} pu",
        )
    )
    out.append(("runaway (zero torque, Y = H = 1)", f"{rotor['runaway_speed_pu']:.3f} pu"))
    return out
