"""``report.html`` of case 1.1 and of a suite, opened in a real headless Chromium (the
system's, started by the test: tests/browser_support.py): every image loads, the verdict is
visible, there is no console error and nothing is fetched. A screenshot of each page is written
under the results (``screenshots/``) for a person to look at."""

from __future__ import annotations

from pathlib import Path

import pytest
from browser_support import chromium, render

from hydrocosim import cli

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    assert chromium() is not None, "no Chromium: apt-get install chromium (.ci/run does)"
    return tmp_path_factory.mktemp("results")


def _look(page: Path, results: Path, name: str):
    shown = render(page)
    shots = results / "screenshots"
    shots.mkdir(exist_ok=True)
    (shots / f"{name}.png").write_bytes(shown.screenshot)
    print(f"screenshot of {page}: {shots / name}.png")
    return shown


def test_the_report_of_case_1_1_renders_its_verdict_and_plots(results):
    out = results / "closure" / "fit5" / "case-1.1"
    argv = ["run", str(SCENARIOS / "closure" / "fit5" / "case-1.1.toml"), "--out", str(out)]
    assert cli.main([*argv, "--no-progress"]) == 0
    shown = _look(out / "report.html", results, "case-1.1")
    assert shown.errors == [] and shown.external == []
    assert shown.images == 4 and shown.broken == []  # timeseries, displacements, orbits, spectrum
    assert shown.verdict_visible
    assert shown.verdict_text.splitlines()[1] == "FAIL"
    assert "speed rise 50.05 % > 45 %: FAIL" in shown.verdict_text
    assert shown.title == "hydrocosim: case 1.1 (fit5, per-unit)"
    assert len(shown.screenshot) > 50_000


def test_the_report_of_a_suite_renders_its_tables_and_figures(results):
    cases = [SCENARIOS / "closure" / "fit5" / "case-1.2.toml", SCENARIOS / "load" / "steady.toml"]
    argv = ["suite", *map(str, cases), "--out", str(results), "--end", "25", "--no-progress"]
    assert cli.main(argv) == 0
    shown = _look(results / "suite" / "report.html", results, "suite")
    assert shown.errors == [] and shown.external == []
    assert shown.images >= 1 and shown.broken == []  # the comparison figure
    assert shown.verdict_visible and "2 scenarios" in shown.verdict_text
    assert "all ran" in shown.verdict_text
