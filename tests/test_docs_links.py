"""The documentation's links hold: relative links of the Markdown pages reach a file and, with
an anchor, a heading of it; every citation ``docs/model.md, <section>`` in the code, scenarios
and tests names a section of docs/model.md."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [
    p
    for p in (
        ROOT / "README.md",
        ROOT / "CONTRIBUTING.md",
        ROOT / "CHANGELOG.md",
        ROOT / "scenarios" / "README.md",
        *sorted((ROOT / "docs").glob("*.md")),
    )
    if p.is_file()
]
LINK = re.compile(r"\]\(([^)\s]+)\)")
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*$", re.MULTILINE)
FENCED = re.compile(r"^```.*?^```", re.MULTILINE | re.DOTALL)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped (not ``_``, which GitHub
    keeps: ``run_ssp``), spaces to hyphens."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def headings(page: Path) -> list[str]:
    return HEADING.findall(FENCED.sub("", page.read_text()))


def test_slug_follows_github():
    assert slug("Closure-law cases") == "closure-law-cases"
    assert slug("Coupling step: how much co-simulation costs in accuracy") == (
        "coupling-step-how-much-co-simulation-costs-in-accuracy"
    )
    assert slug("Running a scenario: `hydrocosim.run`") == "running-a-scenario-hydrocosimrun"
    assert slug("SSP packages: `hydrocosim.export` and `run_ssp`") == (
        "ssp-packages-hydrocosimexport-and-run_ssp"
    )


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_reach_a_file_and_a_heading(page):
    text = FENCED.sub("", page.read_text())
    broken = []
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            broken.append(f"{target}: no file {file}")
        elif anchor and file.suffix == ".md" and anchor not in {slug(h) for h in headings(file)}:
            broken.append(f"{target}: no heading #{anchor} in {file.name}")
    assert not broken, broken


def test_citations_of_docs_model_name_its_sections():
    sections = headings(ROOT / "docs" / "model.md")
    cited = re.compile(r"docs/model\.md,\s+((?:[^\s)]+\s*){1,4})")
    bad = []
    for folder in ("fmus", "orchestrator", "scenarios", "tests", "examples", "benchmarks"):
        for file in (ROOT / folder).rglob("*"):
            if file.suffix not in (".py", ".toml", ".c", ".md") or "__pycache__" in file.parts:
                continue
            if file == Path(__file__).resolve():  # this file cites the form, not a section
                continue
            for match in cited.finditer(file.read_text()):
                # a citation broken over comment lines: drop the comment markers
                text = re.sub(r"^[#*\s]+", "", " ".join(match.group(1).split()))
                if not any(text.startswith(s) for s in sections):
                    bad.append(f"{file.relative_to(ROOT)}: docs/model.md, {text}")
    assert not bad, bad
    assert "Region switches" in sections and "Repairs" in sections


def test_nothing_points_outside_the_project_for_the_model():
    """The model's documentation is docs/model.md: no file cites a reading kept outside the
    repository (a clone from anywhere else would not have it)."""
    outside = re.compile(r"MODEL\.md|\.\./shared/")
    skip = {".git", "build", "dist", "__pycache__", ".mypy_cache", ".ruff_cache", ".pytest_cache"}
    found = []
    for file in ROOT.rglob("*"):
        parts = set(file.relative_to(ROOT).parts)
        if parts & skip or any(p.startswith((".venv", ".hypothesis")) for p in parts):
            continue
        if file.suffix not in (".py", ".md", ".toml", ".c", ".h", ".txt", ".yaml", ".xml"):
            continue
        if file == Path(__file__).resolve():
            continue
        text = file.read_text(errors="replace")
        found += [f"{file.relative_to(ROOT)}: {m.group(0)}" for m in outside.finditer(text)]
    assert not found, found
