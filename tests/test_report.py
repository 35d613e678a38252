"""``report.html``: one self-contained page per run and per suite (the verdict with its
margins, the summary beside the paper's values, every plot inline, the versions), rebuilt from
the folder's files by ``hydrocosim report DIR``. The pages rendered in a real browser:
tests/test_report_browser.py."""

from __future__ import annotations

import json
import re

import pytest
from orchestrator_mocks import MOCK_PATHS, mock_factory
from reliability_support import CLOSURE, LOAD_STEP, write

from hydrocosim import cli
from hydrocosim.unit.describe import format_summary, rise_checks
from hydrocosim.unit.report import REPORT, summary_table, verdict_box, write_report
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.scenario import Overrides
from hydrocosim.unit.suite import write_outputs

JUDGED = {
    "case": "1.3",
    "parameter_set": "fit5",
    "formulation": "per-unit",
    "complete": True,
    "closing_time": 20.0,
    "speed_max": 1.3409,
    "head_max": 1.3006,
    "speed_rise": 0.3409,
    "head_rise": 0.3006,
    "speed_rise_rounded": 0.34,
    "head_rise_rounded": 0.30,
    "speed_rise_limit": 0.45,
    "head_rise_limit": 0.30,
    "guarantee_resolution": 0.01,
    "guarantee_pass": True,
    "guarantee_pass_strict": False,
    "guarantee_note": None,
    "paper": {"guarantee_pass": True, "speed_max": 1.34},
}
"""A judged closure law whose head rise passes only once rounded (case 1.3 of fit5)."""


def _run(tmp_path, text, name, plots=True, overrides=None):
    path = write(tmp_path, text, name)
    return run_scenario(
        path,
        overrides,
        tmp_path / "out" / path.stem,
        fmu_paths=MOCK_PATHS,
        factory=mock_factory(),
        plots=plots,
    )


def test_a_run_writes_a_self_contained_report_of_its_files(tmp_path):
    over = Overrides()
    over.set("parameters.T_w", 2.1, "command line", "--set T_w")
    out = _run(tmp_path, CLOSURE, "case-1.1.toml", overrides=over)
    page = (out.out_dir / REPORT).read_text()
    assert out.files["report"] == out.out_dir / REPORT
    # every plot of the folder inline, nothing fetched from anywhere
    plots = sorted(p.name for p in out.out_dir.glob("*.png"))
    assert plots and page.count('<img src="data:image/png;base64,') == len(plots)
    assert not re.search(r'(src|href)="(?!data:|#)', page)
    assert "<script" not in page and "@import" not in page and "url(" not in page
    # the scenario, its overrides and where they came from, the versions and FMUs
    assert "case-1.1.toml" in page and "parameters.T_w" in page and "command line --set T_w" in page
    meta = json.loads((out.out_dir / "results.json").read_text())
    assert meta["overrides"] == {"parameters.T_w": {"value": 2.1, "from": "command line --set T_w"}}
    for package, version in meta["versions"].items():
        assert f'<td class="text">{package}</td><td class="text">{version}</td>' in page
    # a run that ended before T_close has no verdict, and says why
    assert 'id="verdict" class="verdict none"' in page and "not judged" in page


def test_report_rebuilds_the_same_page_from_the_folder(tmp_path, capsys):
    out = _run(tmp_path, LOAD_STEP, "d5.toml")
    page = (out.out_dir / REPORT).read_bytes()
    (out.out_dir / REPORT).unlink()
    assert cli.main(["report", str(out.out_dir)]) == 0
    assert (out.out_dir / REPORT).read_bytes() == page
    assert f"report written to {out.out_dir / REPORT}" in capsys.readouterr().out
    # a folder that is not a result folder: exit 2, one line naming it
    assert cli.main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{tmp_path}: (report): expected a run or suite" in err


def test_the_verdict_box_gives_each_rise_its_limit_and_margin():
    box = verdict_box(JUDGED)
    assert 'class="verdict pass"' in box and ">PASS<" in box
    # the comparison reads true: the head rise passes only as rounded, and says so
    assert "head rise 30.06 % (30 % rounded) ≤ 30 %: pass, marginal: it fails unrounded" in box
    assert "speed rise 34.09 % ≤ 45 %: pass" in box
    assert "+10.91 points" in box and "-0.06 points" in box
    failing = {**JUDGED, "speed_rise": 0.5005, "speed_rise_rounded": 0.50, "guarantee_pass": False}
    assert 'class="verdict fail"' in verdict_box(failing) and ">FAIL<" in verdict_box(failing)
    assert "speed rise 50.05 % &gt; 45 %: FAIL" in verdict_box(failing)
    assert "no guarantee verdict" in verdict_box({"guarantee_pass": None})


@pytest.mark.parametrize(
    ("rise", "rounded", "limit", "expected"),
    [
        (0.5005, 0.50, 0.45, "speed rise 50.05 % > 45 %: FAIL"),
        (0.1613, 0.16, 0.30, "speed rise 16.13 % <= 30 %: pass"),
        (0.3006, 0.30, 0.30, "speed rise 30.06 % (30 % rounded) <= 30 %: pass, marginal"),
        (0.455, 0.46, 0.455, "speed rise 45.50 % (46 % rounded) > 45.5 %: FAIL"),
    ],
)
def test_every_guarantee_line_is_a_comparison_that_reads_true(rise, rounded, limit, expected):
    s = {**JUDGED, "speed_rise": rise, "speed_rise_rounded": rounded, "speed_rise_limit": limit}
    check = rise_checks(s)[0]
    assert check.text().startswith(expected)
    shown = (
        float(re.search(r"\(([\d.]+) % rounded\)", check.text()).group(1))
        if ("rounded" in check.text())
        else 100 * rise
    )
    sign = re.search(r" (<=|>) ", check.text()).group(1)
    assert (shown <= 100 * limit + 1e-9) == (sign == "<=") == check.passed


def test_the_console_names_both_amplitude_windows_of_a_closure_law():
    s = {
        **JUDGED,
        "end_reason": None,
        "rotor_x_max_mm": 0.658,
        "rotor_y_max_mm": 0.687,
        "rotor_radial_max_mm": 0.690,
        "rotor_radial_max_full_mm": 1.790,
        "rotor_peak_full_time": 22.02,
        "rotor_peak_full_speed_pu": 0.232,
        "critical_speed_pu": 0.424,
        "critical_passage_times": [21.06],
    }
    text = format_summary(s)
    assert "rotor over [0, 20] s: max |x1| 0.658 mm" in text
    assert (
        "rotor over the whole run: radial 1.790 mm at t = 22.02 s (speed 0.232 pu); passes the "
        "critical speed 0.424 pu at t = 21.06 s" in text
    )
    assert "guarantee NB/T 10342-2019: PASS (paper: pass)" in text
    rows = summary_table(s)
    assert "max radial rotor, whole run" in rows and "max |x1| rotor over [0, 20] s" in rows


def test_a_suite_writes_its_report_and_records(tmp_path):
    runs = [
        _run(tmp_path, CLOSURE, "case-1.1.toml"),
        _run(tmp_path, LOAD_STEP, "d5.toml", plots=False),
    ]
    summaries = [dict(r.summary, out_dir=str(r.out_dir)) for r in runs]
    files = write_outputs(summaries, tmp_path / "out" / "suite")
    page = files[REPORT].read_text()
    data = json.loads(files["suite.json"].read_text())
    assert [r["case"] for r in data["records"]] == ["1.1", "load-5"]
    assert "out_dir" not in data["records"][0]  # where the files went is not a metric
    assert page.count('<img src="data:image/png;base64,') == len(
        list((tmp_path / "out" / "suite").glob("*.png"))
    )
    assert 'id="verdict"' in page and "2 scenarios" in page and "Closure laws" in page
    assert not re.search(r'(src|href)="(?!data:|#)', page)
    # rebuilt from suite.json alone, also when named by the results root
    files[REPORT].unlink()
    assert write_report(tmp_path / "out").read_text() == page
