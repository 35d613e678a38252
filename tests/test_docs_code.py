"""The Python code of the README and of docs/api.md runs as written.

Every ```python block of README.md runs on its own, in a fresh namespace; the blocks of
docs/api.md run in order in one namespace (the page is one session). Each file's blocks run in
a temporary folder that has the repository's ``scenarios/`` and ``tests/`` (docs/api.md builds
the two FMUs of ``tests/two_mass``) as links, the folder a reader runs them from; the shell
commands of the pages are not run. The example study of ``examples/`` runs here too.
"""

from __future__ import annotations

import re
import runpy
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^```python\n(.*?)^```$", re.MULTILINE | re.DOTALL)


def python_blocks(page: Path) -> list[str]:
    """The ```python blocks of a Markdown page, in order."""
    return FENCE.findall(page.read_text())


@pytest.fixture
def reader_folder(tmp_path, monkeypatch):
    """A temporary working folder with the repository's scenarios/ and tests/ reachable."""
    for name in ("scenarios", "tests"):
        (tmp_path / name).symlink_to(ROOT / name, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


def run_block(code: str, name: str, namespace: dict) -> None:
    exec(compile(code, name, "exec"), namespace)


def test_the_pages_have_python_blocks():
    assert len(python_blocks(ROOT / "README.md")) >= 1
    assert len(python_blocks(ROOT / "docs" / "api.md")) >= 10


@pytest.mark.parametrize("index", range(len(python_blocks(ROOT / "README.md"))))
def test_readme_python_block_runs(index, reader_folder, capsys):
    code = python_blocks(ROOT / "README.md")[index]
    run_block(code, f"README.md, python block {index + 1}", {"__name__": "__main__"})
    assert capsys.readouterr().out.strip()  # the block shows something
    # the README's runs write nothing unless asked: only the two links are there
    assert sorted(p.name for p in reader_folder.iterdir()) == ["scenarios", "tests"]


def test_api_page_runs_as_one_session(reader_folder, capsys):
    namespace: dict = {"__name__": "__main__"}
    for i, code in enumerate(python_blocks(ROOT / "docs" / "api.md"), start=1):
        run_block(code, f"docs/api.md, python block {i}", namespace)
    out = capsys.readouterr().out
    assert "coupling.step |" in out  # the ScenarioError names the field
    # what the page says it shows
    assert namespace["again"].complete and namespace["two_mass"].scenario is None
    difference = (
        namespace["again"].frame["Shafting.speed"] - namespace["direct"].frame["Shafting.speed"]
    )
    assert float(difference.abs().max()) == 0.0  # the package gives the run to the last bit
    assert namespace["result"].end_reason is not None  # the stop condition ended the run
    assert {"GovernorServo", "PenstockTurbine", "Shafting"} <= set(namespace["fmus"])
    # it wrote only what it was asked to
    written = sorted(p.name for p in reader_folder.iterdir())
    assert written == [
        "load-step.ssp",
        "my-fmus",
        "paper-runner-fit",
        "paper-runner.csv",
        "paper-runner.toml",
        "results-case-1.1",
        "scenarios",
        "tests",
        "two-mass.ssp",
    ]


def test_example_study_runs_and_writes_its_plot(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["closure_law_study.py", str(tmp_path / "plots")])
    ns = runpy.run_path(str(ROOT / "examples" / "closure_law_study.py"), run_name="__main__")
    plot = tmp_path / "plots" / "closure_law_study.png"
    assert ns["plot_file"] == plot and plot.stat().st_size > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plots"]  # nothing else written
    table = ns["comparison"]
    # the paper's case 1.2 as the paper reports it (fit5: within 1 %)
    assert table.loc["speed_max", "case 1.2"] == pytest.approx(1.41, rel=0.01)
    assert table.loc["head_max", "case 1.2"] == pytest.approx(1.22, rel=0.01)
    # a turning point between those of cases 1.2 (0.6) and 1.3 (0.5): lower speed rise than
    # 1.2's (1.405) and higher than 1.3's (1.341), higher head rise than 1.2's
    assert 1.341 < table.loc["speed_max", "my law"] < table.loc["speed_max", "case 1.2"]
    assert table.loc["head_max", "my law"] > table.loc["head_max", "case 1.2"]
    assert ns["mine"].summary["guarantee_pass"] and not ns["strict"].summary["guarantee_pass"]
