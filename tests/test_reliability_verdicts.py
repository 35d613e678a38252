"""A safety verdict is never wrong.

The guarantee judges the maxima of the whole run, and refuses to judge (``guarantee_pass =
None`` with a ``guarantee_note``) a run that cannot support a verdict; the rises are rounded
half up at the resolution in which the limits are stated (whole percent), never to even."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from reliability_support import write

from hydrocosim import cli
from hydrocosim.unit import metrics
from hydrocosim.unit.runner import run_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


# -- rounding --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("speed", "head", "passed"),
    [
        (1.40, 1.295, True),  # 29.5 % rounds up to 30 %: within 30 %
        (1.40, 1.305, False),  # 30.5 % rounds up to 31 %: over 30 % (Python's round gave 30)
        (1.445, 1.20, True),  # 44.5 % rounds up to 45 %: within 45 %
        (1.455, 1.20, False),  # 45.5 % rounds up to 46 %
        (1.40, 1.3049, True),  # 30.49 % rounds down to 30 %
        (1.40, 1.3006, True),  # case 1.3: 30.06 % is 30 %
        (1.4549, 1.20, True),  # 45.49 % is 45 %
    ],
)
def test_rises_are_rounded_half_up_to_whole_percent(speed, head, passed):
    assert metrics.guarantee_check(speed, head, 1.0, 0.45, 0.30, 0.01)[2] is passed


@pytest.mark.parametrize(
    ("rise", "rounded"),
    [(0.295, 0.30), (0.305, 0.31), (0.445, 0.45), (0.455, 0.46), (0.315, 0.32), (0.3006, 0.30)],
)
def test_round_half_up_on_the_decimal_value(rise, rounded):
    assert metrics.round_half_up(rise, 0.01) == rounded
    # the same rise computed from a maximum, with its binary noise (1.305 - 1 < 0.305)
    assert metrics.round_half_up((1.0 + rise) - 1.0, 0.01) == rounded
    # a half-percent resolution and the strict check (resolution 0) are exact too
    assert metrics.round_half_up(rise, 0.005) == pytest.approx(round(rise / 0.005 + 1e-9) * 0.005)
    assert metrics.round_half_up(rise, 0.0) == pytest.approx(rise, abs=1e-12)


def test_a_limit_itself_passes_the_strict_check():
    assert metrics.guarantee_check(1.45, 1.30, 1.0, 0.45, 0.30, 0.0)[2] is True
    assert metrics.guarantee_check(1.45, 1.3000001, 1.0, 0.45, 0.30, 0.0)[2] is False


def test_case_1_3_stays_a_marginal_pass(built_fmus, tmp_path):
    out = run_scenario(
        SCENARIOS / "closure" / "fit5" / "case-1.3.toml", fmu_paths=built_fmus, write=False
    )
    s = out.summary
    assert s["head_rise"] == pytest.approx(0.3006, abs=5e-5)
    assert s["head_rise_rounded"] == 0.30 and s["speed_rise_rounded"] == 0.34
    assert s["guarantee_pass"] is True and s["guarantee_pass_strict"] is False
    assert s["guarantee_note"] is None


# -- the verdict covers the whole transient, or is refused --------------------------
LAW = """\
[scenario]
case = "hostile"
formulation = "per-unit"
parameter_set = "fit5"
end_time = {end}
stop_at_standstill = true

[coupling]
step = 0.01
scheme = "gauss-seidel"
extrapolation = "linear"

[governor]
mode = "law"
law = {law}
"""


@pytest.mark.parametrize(
    ("law", "end", "note"),
    [
        ("[[0.0, 1.0]]", 30.0, "the vanes did not close within the run (the law ends at opening 1"),
        (
            "[[0.0, 1.0], [4.0, 0.9]]",
            30.0,
            "the vanes did not close within the run (the law ends at opening 0.9",
        ),
        (
            "[[0.0, 1.0], [4.0, 0.7], [20.0, 0.0]]",
            10.0,
            "the vanes did not close within the run (they close at t = 20 s, the run ended at",
        ),
    ],
)
def test_a_run_that_cannot_support_a_verdict_is_not_judged(
    built_fmus, tmp_path, capsys, law, end, note
):
    path = write(tmp_path, LAW.format(law=law, end=end))
    out = run_scenario(path, fmu_paths=built_fmus, write=False)
    s = out.summary
    assert s["guarantee_pass"] is None and s["guarantee_note"].startswith("not judged: " + note)
    assert out.record["guarantee_pass"] is None
    if end == 30.0:  # the runaway: the whole run's maximum, not that of an empty window
        assert s["speed_max"] > 2.0 and s["speed_max_time"] > 20.0
        assert s["speed_max_law"] < 1.6


def test_the_cli_says_not_judged_instead_of_pass(built_fmus, tmp_path, monkeypatch, capsys):
    import hydrocosim.fmus.build

    paths = built_fmus
    monkeypatch.setattr(hydrocosim.fmus.build, "ensure_fmus", lambda *a, **k: dict(paths))
    path = write(tmp_path, LAW.format(law="[[0.0, 1.0]]", end=30.0))
    args = ["run", str(path), "--out", str(tmp_path / "o"), "--json", str(tmp_path / "r.json")]
    code = cli.main([*args, "--no-plots", "--no-progress"])
    stdout = capsys.readouterr().out
    assert code == 0
    assert "PASS" not in stdout and "guarantee: not judged: the vanes did not close" in stdout
    assert json.loads((tmp_path / "r.json").read_text())[0]["guarantee_pass"] is None


def test_the_paper_cases_are_judged_on_the_whole_run(built_fmus, tmp_path):
    for case, verdict in (("1.1", False), ("1.2", True)):
        out = run_scenario(
            SCENARIOS / "closure" / "fit5" / f"case-{case}.toml", fmu_paths=built_fmus, write=False
        )
        s = out.summary
        assert s["guarantee_note"] is None and s["guarantee_pass"] is verdict
        assert s["speed_max"] == s["speed_max_law"]  # the maxima lie within the law's window
