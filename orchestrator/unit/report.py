"""``report.html``: one self-contained page per run and per suite, readable offline.

A run's page holds the scenario, the verdict with each rise against its limit and its margin,
the summary beside the paper's values, every plot of the folder (PNG, inline as ``data:`` URIs)
and the versions of the packages and FMUs; a suite's page holds its tables beside the paper's
values, its figures and the versions. Nothing is fetched: no script, no style sheet, no font,
no image outside the file. The page is made from the files of the folder alone
(``summary.json``, ``results.json`` and the plots; a suite's ``suite.json``), so that
``hydrocosim report DIR`` rebuilds it from what is on disk.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import ScenarioError
from ..results import atomic_write
from .describe import amplitude_lines, rise_checks, status_line, tank_lines, verdict

REPORT = "report.html"
"""The file name of a report, in a run's folder and in a suite's tables folder."""
SUITE_RECORDS = "suite.json"
"""The suite's records and versions, in its tables folder: what its report is made from."""

STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 70em; color: #222;
       line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; }
h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; margin-top: 1.6em; }
.status { color: #555; }
.verdict { border: 2px solid #888; border-radius: 6px; padding: 0.6em 1em; margin: 1em 0;
           display: inline-block; min-width: 30em; }
.verdict .word { font-size: 1.6em; font-weight: bold; }
.verdict.pass { border-color: #1a7f37; background: #eaf6ec; }
.verdict.pass .word { color: #1a7f37; }
.verdict.fail { border-color: #c62828; background: #fdecea; }
.verdict.fail .word { color: #c62828; }
.verdict.none { border-color: #888; background: #f3f3f3; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: right; }
th { background: #f0f0f0; }
td.text, th.text { text-align: left; }
td.FAIL, td.fail { color: #c62828; font-weight: bold; }
td.pass { color: #1a7f37; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { color: #555; font-size: 0.9em; }
.wide { overflow-x: auto; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
"""

PLOT_CAPTIONS = {
    "timeseries.png": "Speed, head, flow, torque and guide-vane opening over time",
    "displacements.png": "Rotor (x1, y1) and runner (x2, y2) displacements over time",
    "orbits.png": "Orbits of the rotor and the runner over chosen time windows",
    "spectrogram.png": "Spectrogram of the rotor displacement x1 with the 1x line and the "
    "critical speed",
    "tank.png": "Surge tank level: upsurge and downsurge",
    "comparison.png": "Closure-law maxima beside the paper's (cf. Fig. 13)",
    "rejections.png": "Rotor displacement at load rejection (cf. Fig. 3)",
}
"""Captions of the plots hydrocosim writes (other PNGs of a folder get their file name)."""


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _num(v: Any, spec: str = ".4g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int | float):
        return format(v, spec)
    return str(v)


def _table(
    header: Sequence[str], rows: Iterable[Sequence[Any]], text_columns: Iterable[int] = (0,)
) -> str:
    text = set(text_columns)
    out = ["<table>", "<tr>" + "".join(f"<th>{_e(h)}</th>" for h in header) + "</tr>"]
    for row in rows:
        cells = []
        for i, v in enumerate(row):
            shown = _num(v)
            classes = []
            if i in text:
                classes.append("text")
            if shown in ("pass", "FAIL", "fail"):
                classes.append(shown)
            cls = f' class="{" ".join(classes)}"' if classes else ""
            cells.append(f"<td{cls}>{_e(shown)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _frame_table(frame: pd.DataFrame) -> str:
    if frame.empty:
        return "<p>(none)</p>"
    rows = frame.astype(object).where(frame.notna(), None).itertuples(index=False)
    text = [i for i, c in enumerate(frame.columns) if frame[c].dtype == object]
    return '<div class="wide">' + _table([str(c) for c in frame.columns], rows, text) + "</div>"


def _figures(folder: Path, names: Iterable[str] | None = None) -> str:
    """Every PNG of ``folder`` (or the ones named), inline."""
    files = sorted(folder.glob("*.png")) if names is None else [folder / n for n in names]
    parts = []
    for f in files:
        if not f.is_file():
            continue
        data = base64.b64encode(f.read_bytes()).decode("ascii")
        caption = PLOT_CAPTIONS.get(f.name, f.name)
        parts.append(
            f'<figure><img src="data:image/png;base64,{data}" alt="{_e(caption)}">'
            f"<figcaption>{_e(f.name)}: {_e(caption)}</figcaption></figure>"
        )
    return "\n".join(parts) or "<p>(no plots: the run was made with --no-plots)</p>"


def _versions(versions: Mapping[str, Any], fmus: Mapping[str, Any] | None = None) -> str:
    parts = [_table(["package", "version"], sorted(versions.items()), (0, 1))]
    if fmus:
        rows = [
            (name, f.get("file"), f.get("generation_tool"), f.get("version"), f.get("guid"))
            for name, f in fmus.items()
        ]
        parts.append(_table(["block", "FMU", "generation tool", "version", "GUID"], rows, range(5)))
    return "\n".join(parts)


def _page(title: str, body: str) -> str:
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{_e(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}\n"
        "</body>\n</html>\n"
    )


def verdict_box(s: Mapping[str, Any]) -> str:
    """The verdict of a closure-law run with each rise, its limit and margin; for another run
    the reason there is no verdict."""
    word = verdict(dict(s))
    checks = rise_checks(dict(s))
    kind = "none" if not checks else ("pass" if s.get("guarantee_pass") else "fail")
    if not word:
        word = "no guarantee verdict"
        detail = "<p>The NB/T 10342-2019 guarantee judges closure laws; this run is not one.</p>"
    elif not checks:
        word, detail = "not judged", f"<p>{_e(s.get('guarantee_note'))}</p>"
    else:
        rows = [
            (
                f"{c.quantity} rise",
                f"{c.rise_pct:.2f} %",
                f"{c.rounded_pct:g} %",
                f"{c.limit_pct:g} %",
                f"{c.margin_pct:+.2f} points",
                "pass" if c.passed else "FAIL",
            )
            for c in checks
        ]
        lines = "".join(f"<li>{_e(c.text('≤'))}</li>" for c in checks)
        ref = (s.get("paper") or {}).get("guarantee_pass")
        paper = "" if ref is None else f"<p>The paper: {'pass' if ref else 'fail'}.</p>"
        detail = (
            f"<ul>{lines}</ul>"
            + _table(
                ["", "rise", "rounded", "limit", "margin (limit − rise)", "verdict"],
                rows,
            )
            + paper
        )
    return (
        f'<div id="verdict" class="verdict {kind}"><div>NB/T 10342-2019 guarantee</div>'
        f'<div class="word">{_e(word)}</div>{detail}</div>'
    )


SUMMARY_ROWS: tuple[tuple[str, str, str | None, str, str], ...] = (
    ("max speed", "speed_max", "speed_max", "pu", ".4f"),
    ("  at", "speed_max_time", "speed_max_time", "s", ".2f"),
    ("max head", "head_max", "head_max", "pu", ".4f"),
    ("  at", "head_max_time", "head_max_time", "s", ".2f"),
    ("max |x1| rotor", "rotor_x_max_mm", "rotor_x_max_mm", "mm", ".3f"),
    ("max |y1| rotor", "rotor_y_max_mm", "rotor_y_max_mm", "mm", ".3f"),
    ("max radial rotor", "rotor_radial_max_mm", None, "mm", ".3f"),
    ("max radial rotor, whole run", "rotor_radial_max_full_mm", None, "mm", ".3f"),
    ("  at", "rotor_peak_full_time", None, "s", ".2f"),
    ("max |x2| runner", "runner_x_max_mm", None, "mm", ".3f"),
    ("max |y2| runner", "runner_y_max_mm", None, "mm", ".3f"),
    ("max radial runner", "runner_radial_max_mm", None, "mm", ".3f"),
    ("steady |x1| before the step", "steady_x_max_mm", "steady_x_mm", "mm", ".3f"),
    ("settled |x1|", "settled_x_max_mm", "settled_x_mm", "mm", ".3f"),
    ("settled change of |x1|", "settled_change_x", "settled_change_x", "%", "+.1%"),
    ("response time (2 %)", "response_time", "response_time", "s", ".2f"),
    ("surge tank upsurge", "tank_upsurge_m", None, "m", ".3f"),
    ("  highest level at", "tank_level_max_time", None, "s", ".2f"),
    ("surge tank downsurge", "tank_downsurge_m", None, "m", ".3f"),
    ("  lowest level at", "tank_level_min_time", None, "s", ".2f"),
)
"""Rows of a run's summary table: label, summary key, key of the paper's value, unit, format."""


def summary_table(s: Mapping[str, Any]) -> str:
    """The run's metrics beside the paper's values, with the difference (in % of the paper's
    value; in seconds for a time)."""
    paper = s.get("paper") or {}
    t_close = s.get("closing_time")
    rows = []
    for label, key, pkey, unit, spec in SUMMARY_ROWS:
        value = s.get(key)
        if value is None:
            continue
        windowed = key.startswith(("rotor_", "runner_")) and not ("full" in key or "peak" in key)
        if t_close is not None and windowed:
            label += f" over [0, {t_close:g}] s"
        ref = paper.get(pkey) if pkey else None
        diff = ""
        if isinstance(ref, int | float) and not isinstance(ref, bool):
            if unit == "s":
                diff = f"{value - ref:+.2f} s"
            elif unit == "%":
                diff = f"{100.0 * (value - ref):+.1f} points"
            elif ref:
                diff = f"{100.0 * (value - ref) / abs(ref):+.1f} %"
        shown_ref = "" if ref is None else format(ref, spec)
        rows.append((label.strip(), format(value, spec), shown_ref, diff, unit))
    return _table(["quantity", "simulated", "paper", "difference", "unit"], rows, (0, 4))


def run_report_html(folder: Path) -> str:
    """The report of the run whose files are in ``folder``."""
    summary = _read_json(folder / "summary.json", folder)
    meta = _read_json(folder / "results.json", folder)
    s = summary
    title = f"case {s.get('case')} ({s.get('parameter_set')}, {s.get('formulation')})"
    scenario_name = s.get("scenario") or meta.get("ssp") or "a scenario built in code"
    overrides = meta.get("overrides") or {}
    notes = [*amplitude_lines(s), *tank_lines(s)]
    if s.get("tank_level_note"):
        notes.append(f"  surge tank: {s['tank_level_note']}")
    warnings = [f"<li>{_e(w)}</li>" for w in s.get("validity_warnings") or []]
    body = [
        f"<h1>hydrocosim: {_e(title)}</h1>",
        f'<p class="status">{_e(status_line(s))}</p>',
        f"<p>Scenario <code>{_e(scenario_name)}</code>; coupling {_e(s.get('scheme'))}, "
        f"extrapolation {_e(s.get('extrapolation'))}, step {_num(s.get('step'), 'g')} s.</p>",
        verdict_box(s),
        "<h2>Summary</h2>",
        summary_table(s),
        "<pre>" + _e("\n".join(line.strip() for line in notes)) + "</pre>",
    ]
    if warnings:
        body.append("<p>Where the deviation model leaves its range:</p><ul>" + "".join(warnings))
        body.append("</ul>")
    body += ["<h2>Plots</h2>", _figures(folder), "<h2>Scenario</h2>"]
    if overrides:
        rows = [(k, json.dumps(v.get("value")), v.get("from")) for k, v in overrides.items()]
        body.append("<p>Overrides of the scenario file:</p>")
        body.append(_table(["field", "value", "given by"], rows, (0, 1, 2)))
    body.append(
        "<details><summary>the scenario as run (every field)</summary><pre>"
        + _e(json.dumps(meta.get("scenario"), indent=2))
        + "</pre></details>"
    )
    body += ["<h2>Versions</h2>", _versions(meta.get("versions") or {}, meta.get("fmus"))]
    return _page(f"hydrocosim: {title}", "\n".join(body))


def suite_report_html(folder: Path) -> str:
    """The report of the suite whose tables folder is ``folder``."""
    from . import suite_tables as suite_module

    data = _read_json(folder / SUITE_RECORDS, folder)
    records = data.get("records") or []
    n_bad = sum(1 for r in records if r.get("error"))
    closure = suite_module.closure_table(records)
    judged = closure[closure["verdict"] != "-"] if not closure.empty else closure
    agree = (
        int((judged["verdict"].str.lower() == judged["verdict_paper"]).sum()) if len(judged) else 0
    )
    kind = "pass" if n_bad == 0 else "fail"
    box = (
        f'<div id="verdict" class="verdict {kind}"><div>{len(records)} scenarios</div>'
        f'<div class="word">{"all ran" if n_bad == 0 else f"{n_bad} did not complete"}</div>'
        f"<p>{len(judged)} closure laws judged; the verdict agrees with the paper's for "
        f"{agree} of them.</p></div>"
    )
    body = [
        "<h1>hydrocosim: suite report</h1>",
        box,
        "<h2>Closure laws</h2>",
        "<p>Maxima over the whole run; verdict NB/T 10342-2019 (speed rise ≤ 45 %, head rise "
        "≤ 30 %, rises rounded half up to whole percent); rotor amplitudes over [0, T_close] "
        "[mm]; the paper's values beside.</p>",
        _frame_table(closure),
        "<h2>Steady operation and load steps</h2>",
        _frame_table(suite_module.load_table(records)),
    ]
    windows = suite_module.window_table(records)
    if not windows.empty:
        body += ["<h2>Load rejections</h2>", _frame_table(windows)]
    waterways = suite_module.waterway_table(records)
    if not waterways.empty:
        body += ["<h2>Rigid against elastic waterway</h2>", _frame_table(waterways)]
    errors = [r for r in records if r.get("error")]
    if errors:
        body.append("<h2>Runs that did not complete</h2><ul>")
        body += [f"<li>{_e(r.get('scenario'))}: {_e(r['error'])}</li>" for r in errors]
        body.append("</ul>")
    body += ["<h2>Figures</h2>", _figures(folder)]
    body += ["<h2>Versions</h2>", _versions(data.get("versions") or {})]
    return _page("hydrocosim: suite report", "\n".join(body))


def _read_json(path: Path, folder: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(
            str(folder), "(report)", f"expected a run or suite result folder: no {path.name}"
        ) from None
    except (OSError, ValueError) as exc:
        raise ScenarioError(str(path), "(report)", f"expected readable JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ScenarioError(str(path), "(report)", "expected a JSON object")
    return data


def is_suite_folder(folder: Path) -> bool:
    """Whether ``folder`` is a suite's tables folder (it holds ``suite.json``)."""
    return (Path(folder) / SUITE_RECORDS).is_file()


def write_report(folder: Path | str, into: Path | str | None = None) -> Path:
    """Write ``report.html`` of the run or suite whose files are in ``folder`` (a suite's
    results root stands for its tables folder) into ``into`` (default that folder),
    atomically; returns its path. :class:`ScenarioError` (exit 2) for a folder that holds
    neither."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ScenarioError(str(folder), "(report)", "expected a result folder")
    from .result_paths import TABLES_FOLDER

    if not (folder / "summary.json").is_file() and is_suite_folder(folder / TABLES_FOLDER):
        folder = folder / TABLES_FOLDER  # a suite's results root: its tables folder
    text = suite_report_html(folder) if is_suite_folder(folder) else run_report_html(folder)
    target = Path(into) if into is not None else folder

    def write(path: Path) -> None:
        path.write_text(text, encoding="utf-8")

    return atomic_write(target / REPORT, write)
