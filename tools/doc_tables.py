"""The result tables of the documentation, made from the JSON the commands write.

    python tools/doc_tables.py            # rewrite every generated table of the docs
    python tools/doc_tables.py --check    # exit 1, naming the tables, if a page differs
    python tools/doc_tables.py --refresh suite.json [...]   # rerun what writes a source first

No result is typed into a page by hand: each table of docs/*.md that shows results sits between

    <!-- generated: NAME -->
    ...
    <!-- end generated -->

and is written by the function registered as NAME (:data:`TABLES`) from the JSON files of
``docs/data/`` (:data:`SOURCES`: the output of ``hydrocosim suite --json``, ``hydrocosim steps
--json``, ``hydrocosim rotor --json`` and ``benchmarks/run.py --json``, committed). The test
``tests/test_doc_tables.py`` regenerates every table from those files and fails when a page
differs; a slow test reruns the suite and checks the committed records against it.

**Adding a table**: write a function of the loaded sources that returns the Markdown, register
it with ``@table("NAME", "SOURCE", ...)``, put the two marker lines where it goes in a page
(the text between them is replaced) and run this command. A new source is an entry of
:data:`SOURCES`: the command that writes it.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data"
PAGES = ("README.md", "docs/*.md", "benchmarks/README.md")
"""The pages whose generated tables this command writes."""
BLOCK = re.compile(
    r"(?P<head><!-- generated: (?P<name>[\w.-]+) -->\n)(?P<body>.*?)"
    r"(?P<tail><!-- end generated -->)",
    re.DOTALL,
)


@dataclass(frozen=True)
class Source:
    """A JSON file of docs/data and the command that writes it (``{out}``: the file,
    ``{tmp}``: a scratch folder)."""

    command: tuple[str, ...]
    minutes: float
    """About how long the command takes on a 2-core machine."""


SOURCES: dict[str, Source] = {
    "suite.json": Source(
        ("hydrocosim", "suite", "scenarios/", "--jobs", "2", "--no-plots", "--no-progress",
         "--out", "{tmp}", "--json", "{out}"),
        3,
    ),
    "suite-elastic-f0.json": Source(
        ("hydrocosim", "suite", "scenarios/elastic/closure", "scenarios/elastic/load",
         "--set", "f_p=0", "--jobs", "2", "--no-plots", "--no-progress", "--out", "{tmp}",
         "--json", "{out}"),
        1,
    ),
    "steps-decrease-5.json": Source(
        ("hydrocosim", "steps", "scenarios/load/decrease-5.toml", "--no-plots",
         "--no-progress", "--out", "{tmp}", "--json", "{out}"),
        4,
    ),
    "steps-case-1.1.json": Source(
        ("hydrocosim", "steps", "scenarios/closure/fit5/case-1.1.toml", "--end", "20",
         "--no-plots", "--no-progress", "--out", "{tmp}", "--json", "{out}"),
        2,
    ),
    "rotor-table1.json": Source(
        ("hydrocosim", "rotor", "--no-plots", "--out", "{tmp}", "--json", "{out}"), 0.2
    ),
    "bench.json": Source((sys.executable, "benchmarks/run.py", "--json", "{out}"), 8),
    "install.json": Source(
        (sys.executable, "tools/measure_install.py", "--tests", "--json", "{out}"), 60
    ),
}  # fmt: skip
"""Every source of the tables, and how to make it again (``--refresh``)."""


@dataclass(frozen=True)
class Table:
    name: str
    sources: tuple[str, ...]
    render: Callable[..., str]


TABLES: dict[str, Table] = {}
"""Every generated table by name: a function of its sources (loaded JSON) to Markdown."""


def table(name: str, *sources: str) -> Callable[[Callable[..., str]], Callable[..., str]]:
    """Register ``render(*loaded sources) -> Markdown`` as the table ``name``."""

    def register(render: Callable[..., str]) -> Callable[..., str]:
        unknown = [s for s in sources if s not in SOURCES]
        if unknown:
            raise ValueError(f"table {name}: unknown sources {unknown}")
        TABLES[name] = Table(name, sources, render)
        return render

    return register


# -- formatting -------------------------------------------------------------------------------
def markdown(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def num(v: Any, spec: str = ".3f") -> str:
    """``v`` formatted, blank if missing."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return format(v, spec)


def beside(v: Any, ref: Any, spec: str = ".3f", ref_spec: str = "g") -> str:
    """``value (paper)``, or the value alone where the paper gives none."""
    return num(v, spec) + (f" ({num(ref, ref_spec)})" if ref is not None else "")


def pct(v: Any, spec: str = ".2f") -> str:
    """A fraction as a percentage."""
    return "" if v is None else format(100.0 * v, spec)


def verdict(r: dict[str, Any]) -> str:
    """``pass``, ``fail``, ``pass, marginal`` (passes rounded, fails unrounded), ``-``."""
    v = r.get("guarantee_pass")
    if v is None:
        return "-"
    if v and r.get("guarantee_pass_strict") is False:
        return "pass, marginal"
    return "pass" if v else "fail"


def _case_key(r: dict[str, Any]) -> tuple:
    parts = str(r.get("case", "")).split(".")
    try:
        return (0, tuple(int(p) for p in parts))
    except ValueError:
        return (1, tuple(parts))


def pick(records: list[dict[str, Any]], folder: str) -> list[dict[str, Any]]:
    """The records of the scenarios below ``folder`` (a path below scenarios/), in case order."""
    prefix = folder.rstrip("/") + "/"
    return sorted(
        (r for r in records if str(r.get("scenario", "")).startswith(prefix)), key=_case_key
    )


def records(data: Any) -> list[dict[str, Any]]:
    """The records of a ``suite --json`` file."""
    return list(data)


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
        rows.append((r["case"], *windows, "yes" if not warnings else f"no: {len(warnings)} limits"))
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
    reservoir = {r["case"]: r for r in pick(suite, "elastic/closure")}
    rows = []
    for r in tanks:
        base = reservoir.get(str(r["case"]).split("-")[0])
        rows.append(
            (
                r["case"],
                pct(r["head_max"] - 1.0 if r.get("formulation") == "per-unit" else r["head_max"]),
                "" if base is None else pct(base["head_max"] - 1.0),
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
@table("closure-passages", "suite.json")
def closure_passages(suite: list[dict[str, Any]]) -> str:
    rows = []
    for r in pick(suite, "closure/fit5"):
        passages = r.get("critical_passage_times") or []
        passage = passages[0] if passages else None
        early = passage is not None and passage <= r["closing_time"]
        mark = (lambda s: f"**{s}**") if early else (lambda s: s)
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
    early = [r for r in runs if r["critical_passage_times"][0] <= r["closing_time"]]
    late = [r for r in runs if r not in early]

    def span(values: list[float], spec: str = ".2f") -> str:
        lo, hi = min(values), max(values)
        return f"{lo:{spec}}" if f"{lo:{spec}}" == f"{hi:{spec}}" else f"{lo:{spec}}–{hi:{spec}}"

    delay = [r["rotor_peak_full_time"] - r["critical_passage_times"][0] for r in runs]
    ratio = [r["rotor_peak_full_speed_pu"] / r["critical_speed_pu"] for r in runs]
    lines = [
        f"* Cases {', '.join(r['case'] for r in early)} pass the critical speed "
        f"({runs[0]['critical_speed_pu']:.3f} pu) before T_close: their maximum over "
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


# -- the coupling step (docs/results.md) ------------------------------------------------------
@table("coupling-steps", "steps-decrease-5.json", "steps-case-1.1.json")
def coupling_steps(*studies: dict[str, Any]) -> str:
    rows = []
    for study, name in zip(studies, ("load −5 %", "case 1.1"), strict=True):
        by = {(r["scheme"], r["step"]): r for r in study["rows"]}
        for scheme in dict.fromkeys(r["scheme"] for r in study["rows"]):
            a, b = by.get((scheme, 0.01)), by.get((scheme, 0.001))
            if a is None or b is None:
                continue
            order = study["order"].get(scheme)
            rows.append(
                (
                    name,
                    scheme.replace("gauss-seidel", "Gauss-Seidel")
                    .replace("jacobi", "Jacobi")
                    .replace("+extrapolation", " + extrapolation"),
                    "10 ms / 1 ms",
                    f"{a['speed_error_rel']:.1e} / {b['speed_error_rel']:.1e}",
                    f"{a['head_error_rel']:.1e} / {b['head_error_rel']:.1e}",
                    f"{a['displacement_error_max']:.1e} / {b['displacement_error_max']:.1e}",
                    num(order, ".2f"),
                )
            )
    header = (
        "scenario", "scheme", "step", "speed err (rel)", "head err (rel)", "rotor x1/y1 err [m]",
        "order (speed)",
    )  # fmt: skip
    return markdown(header, rows)


# -- performance (docs/results.md) -----------------------------------------------------------
def _benchmark_module() -> Any:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import run  # benchmarks/run.py: the targets of every section

    return run


@table("benchmark-targets", "bench.json")
def benchmark_targets(bench: dict[str, Any]) -> str:
    run = _benchmark_module()
    rows = []
    for section in run.SECTIONS:
        for t in section.targets:
            met = bench.get("targets_met", {}).get(t.key)
            value = bench.get(t.key)
            shown = "n/a" if value is None else f"{value:.3g}"
            rows.append(
                (
                    t.label,
                    f"`{t.key}`",
                    shown,
                    "n/a" if met is None else ("met" if met else "not met"),
                )
            )
    return markdown(("target", "key", "value", "met"), rows)


@table("benchmark-machine", "bench.json")
def benchmark_machine(bench: dict[str, Any]) -> str:
    m = bench.get("machine", {})
    packages = ", ".join(f"{k} {v}" for k, v in (m.get("packages") or {}).items() if v)
    load = m.get("load_average")
    return (
        f"{m.get('usable_cores')} of {m.get('cores')} cores ({m.get('cpu')}), "
        f"{m.get('memory_gb')} GB, Python {m.get('python')}; {packages}; load average at the "
        f"start {', '.join(f'{x:.2f}' for x in load) if load else 'unknown'}."
    )


def _section_table(section: Any) -> Callable[[dict[str, Any]], str]:
    def render(bench: dict[str, Any]) -> str:
        rows = section.rows(bench)
        if not rows:
            return f"(section {section.name} was not measured: `--no-{section.name}`)"
        header, *body = rows
        return markdown([c or " " for c in header], [[c.strip() for c in r] for r in body])

    return render


for _section in _benchmark_module().SECTIONS:  # one table per section: a new section, a new table
    table(f"benchmark-{_section.name}", "bench.json")(_section_table(_section))


# -- the install (docs/install.md, README.md) -----------------------------------------------
EXTRA_USE = {
    ".": "hydrocosim alone: the command, the Python API, the FMU builds",
    ".[test]": "the README's test command (pytest, hypothesis)",
    ".[studies]": "sweep, optimize, calibrate (Dask, pymoo, bokeh, tomli-w)",
    ".[interop]": "FMI 3.0 pythonfmu FMUs, libcosim, ecos",
    ".[crosscheck]": "the tests against ROSS and RTHYM-MOC",
    ".[bench]": "benchmarks/run.py (pyinstrument, libcosimpy)",
    ".[dev]": "ruff, mypy, pre-commit",
    ".[all]": "every extra: what .ci/run installs",
}


@table("install-extras", "install.json")
def install_extras(install: dict[str, Any]) -> str:
    base = next(e for e in install["extras"] if e["spec"] == ".")
    rows = [
        (
            f'`pip install "{e["spec"]}"`',
            EXTRA_USE.get(e["spec"], ""),
            f"{e['venv_mb']}",
            "" if e["spec"] == "." else f"+{e['venv_mb'] - base['venv_mb']}",
            f"{e['install_s']:.0f}",
        )
        for e in install["extras"]
    ]
    return markdown(("install", "for", "venv [MiB]", "over `.`", "time [s]"), rows)


@table("install-conditions", "install.json")
def install_conditions(install: dict[str, Any]) -> str:
    load = install.get("load_average_at_start")
    r = install["readme_command_1"]
    return (
        f"Measured at commit {install['commit']} in a fresh clone, Python {install['python']}, "
        f"{install['cores']} cores, a warm pip cache (pip {r['pip']}), load average "
        f"{load[0]:.1f} at the start (other work on the machine: the times are upper bounds)."
        if load
        else f"Measured at commit {install['commit']} in a fresh clone."
    )


@table("install-readme", "install.json")
def install_readme(install: dict[str, Any]) -> str:
    r = install["readme_command_1"]
    return (
        f"Measured in a fresh clone with a warm pip cache: {r['venv_mb']} MiB of venv, "
        f"{r['install_s'] / 60:.0f} min to install and {r['run_s']:.0f} s for the first run, "
        "FMU builds included ([docs/install.md](docs/install.md))."
    )


@table("install-tests", "install.json")
def install_tests(install: dict[str, Any]) -> str:
    t = install.get("readme_command_2")
    if t is None:
        return "(not measured: `python tools/measure_install.py --tests`)"
    skipped = [line.split(":")[1].split(" is ")[0].strip() for line in t["summary"][:-1]]
    return (
        f"In that venv the test command took {t['tests_s'] / 60:.0f} min: {t['summary'][-1]}"
        + (f"; the skips are those of {', '.join(skipped)}, not installed" if skipped else "")
        + "."
    )


# -- figures ----------------------------------------------------------------------------------
def coupling_figure(path: Path) -> Path:
    """docs/figures/coupling.png: the unit's blocks and every connection the master makes
    (``hydrocosim.unit.interface.unit_connections``), drawn from the code."""
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    from hydrocosim.unit.interface import LOAD_TORQUE_INPUT, unit_connections
    from hydrocosim.unit.plotting import save_figure

    where = {
        "GovernorServo": (0.5, 0.78),
        "PenstockTurbine": (0.18, 0.36),
        "Shafting": (0.82, 0.36),
    }
    what = {
        "GovernorServo": "PID governor and servomotor\n(or a closure law)",
        "PenstockTurbine": "water column and\nsurface-cluster turbine",
        "Shafting": "unit speed and rotor\nlateral vibration",
    }
    fig = Figure(figsize=(7.2, 3.9))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    for name, (x, y) in where.items():
        ax.add_patch(
            FancyBboxPatch((x - 0.14, y - 0.09), 0.28, 0.18, boxstyle="round,pad=0.01",
                           fc="#e8f0fa", ec="#2a5d9f", lw=1.2)
        )  # fmt: skip
        ax.text(x, y + 0.035, f"{name}.fmu", ha="center", weight="bold", fontsize=9)
        ax.text(x, y - 0.04, what[name], ha="center", va="center", fontsize=7.5)
    edges: dict[tuple[str, str], list[str]] = {}
    for c in unit_connections():
        edges.setdefault((c.source.block, c.target.block), []).append(c.source.variable)
    half = (0.15, 0.10)  # half width and height of a box, with a margin

    def edge_point(centre: tuple[float, float], d: tuple[float, float]) -> tuple[float, float]:
        t = min(half[0] / abs(d[0]) if d[0] else 9.0, half[1] / abs(d[1]) if d[1] else 9.0)
        return centre[0] + t * d[0], centre[1] + t * d[1]

    for (a, b), names in edges.items():
        (x0, y0), (x1, y1) = where[a], where[b]
        length = ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5
        d = ((x1 - x0) / length, (y1 - y0) / length)
        n = (-d[1], d[0])  # to the left of the direction of flow
        side = 0.035 if (b, a) in edges else 0.0  # two-way pairs: one arrow each side
        p0, p1 = edge_point((x0, y0), d), edge_point((x1, y1), (-d[0], -d[1]))
        p0 = (p0[0] + side * n[0], p0[1] + side * n[1])
        p1 = (p1[0] + side * n[0], p1[1] + side * n[1])
        ax.add_patch(
            FancyArrowPatch(p0, p1, arrowstyle="-|>", mutation_scale=12, lw=1.0, color="0.25")
        )
        off = 0.03 if side else 0.0
        mx, my = (p0[0] + p1[0]) / 2 + off * n[0], (p0[1] + p1[1]) / 2 + off * n[1]
        ax.text(mx, my, ", ".join(names), ha="center", va="center", fontsize=7.5, color="0.15",
                bbox={"fc": "white", "ec": "none", "pad": 1})  # fmt: skip
    block, variable = LOAD_TORQUE_INPUT
    x, y = where[block]
    ax.annotate(
        f"{variable}\n(the scenario's load)", (x + 0.1, y - 0.09), xytext=(x + 0.1, y - 0.27),
        ha="center", fontsize=7.5, arrowprops={"arrowstyle": "-|>", "color": "0.25"},
    )  # fmt: skip
    ax.text(
        0.02, 0.04, "one master (hydrocosim.cosim on fmpy) exchanges these at every\n"
        "communication step: Gauss-Seidel with extrapolation, 10 ms by default",
        fontsize=7, color="0.35",
    )  # fmt: skip
    return save_figure(fig, path, dpi=120)


FIGURES: dict[str, Callable[[Path], Path]] = {"coupling.png": coupling_figure}
"""Figures of the docs made from the code (written into docs/figures/ by this command)."""


# -- the command -----------------------------------------------------------------------------
def load_sources(names: Iterable[str], data: Path = DATA) -> dict[str, Any]:
    """The JSON of each source named."""
    return {n: json.loads((data / n).read_text()) for n in names}


def render(name: str, data: Path = DATA, loaded: dict[str, Any] | None = None) -> str:
    """The Markdown of table ``name`` from the sources in ``data`` (or those ``loaded``)."""
    t = TABLES[name]
    loaded = loaded if loaded is not None else load_sources(t.sources, data)
    return t.render(*(loaded[s] for s in t.sources)).rstrip("\n") + "\n"


def pages(root: Path = ROOT) -> list[Path]:
    """The pages this command writes into."""
    return sorted(p for pattern in PAGES for p in root.glob(pattern))


def regenerate(text: str, data: Path = DATA, where: str = "") -> str:
    """``text`` with every generated block rewritten; ``KeyError`` for an unknown table."""
    cache: dict[str, Any] = {}

    def one(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in TABLES:
            raise KeyError(f"{where}: no table named {name!r} (tools/doc_tables.py TABLES)")
        need = [s for s in TABLES[name].sources if s not in cache]
        cache.update(load_sources(need, data))
        return m.group("head") + render(name, data, cache) + m.group("tail")

    return BLOCK.sub(one, text)


def used_tables(root: Path = ROOT) -> dict[str, list[Path]]:
    """Each table name and the pages that show it."""
    out: dict[str, list[Path]] = {}
    for page in pages(root):
        for m in BLOCK.finditer(page.read_text()):
            out.setdefault(m.group("name"), []).append(page)
    return out


def check(root: Path = ROOT, data: Path = DATA) -> list[Path]:
    """The pages whose generated tables differ from what the sources give."""
    return [
        p
        for p in pages(root)
        if regenerate(p.read_text(), data, str(p.relative_to(root))) != p.read_text()
    ]


def refresh(names: Sequence[str], data: Path = DATA) -> None:
    """Rerun the commands that write the sources ``names`` (slow: :attr:`Source.minutes`)."""
    for name in names:
        source = SOURCES[name]
        with tempfile.TemporaryDirectory(prefix="doc-tables-") as tmp:
            out = Path(tmp) / name
            argv = [a.format(out=out, tmp=Path(tmp) / "results") for a in source.command]
            print(f"{name}: {' '.join(argv)} (about {source.minutes:g} min)", flush=True)
            done = subprocess.run(argv, cwd=ROOT, check=False)
            if not out.is_file():
                raise SystemExit(f"{name}: the command wrote nothing (exit {done.returncode})")
            (data / name).write_text(out.read_text())


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a page differs")
    parser.add_argument(
        "--refresh", nargs="+", metavar="SOURCE", choices=sorted(SOURCES), help="rerun first"
    )
    args = parser.parse_args(argv)
    if args.refresh:
        refresh(args.refresh)
    if args.check:
        stale = check()
        for p in stale:
            print(f"{p.relative_to(ROOT)}: generated tables differ (python tools/doc_tables.py)")
        return 1 if stale else 0
    for p in pages():
        text = p.read_text()
        new = regenerate(text, where=str(p.relative_to(ROOT)))
        if new != text:
            p.write_text(new)
            print(f"{p.relative_to(ROOT)}: tables rewritten")
    for name, draw in FIGURES.items():
        print(f"{draw(ROOT / 'docs' / 'figures' / name).relative_to(ROOT)}: drawn")
    return 0


if __name__ == "__main__":
    sys.exit(main())
