"""The docs' result tables are made by tools/doc_tables.py from the committed JSON of
docs/data/, never typed: every generated block of every page is what its sources give, every
block names a table and every table is shown, a new table is a function and two marker lines.
The committed records are checked against fresh runs: the rotor analysis here, the whole
suite in a slow test (the steps studies and the benchmark only by rerunning the command,
``python tools/doc_tables.py --refresh ...``: minutes, and the benchmark's figures are timings
of one machine)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import doctables as doc_tables  # noqa: E402  (tools/doctables: the command of tools/doc_tables.py)


def test_every_generated_table_of_the_docs_is_what_its_sources_give():
    stale = doc_tables.check()
    assert stale == [], f"run python tools/doc_tables.py: {stale}"


def test_every_block_names_a_table_and_every_table_and_source_is_used():
    used = doc_tables.used_tables()
    assert set(used) == set(doc_tables.TABLES)
    needed = {s for t in doc_tables.TABLES.values() for s in t.sources}
    assert needed == set(doc_tables.SOURCES)
    assert sorted(p.name for p in doc_tables.DATA.glob("*.json")) == sorted(needed)
    # docs/results.md holds the paper's cases, the coupling step and the speed
    results = {t for t, pages in used.items() if ROOT / "docs" / "results.md" in pages}
    assert {"closure-fit5", "load-steps", "coupling-steps", "benchmark-targets"} <= results


def test_a_new_table_is_a_function_and_two_marker_lines(monkeypatch, tmp_path):
    monkeypatch.setattr(doc_tables, "TABLES", dict(doc_tables.TABLES))

    @doc_tables.table("fastest-closure", "suite.json")
    def fastest(suite):
        r = min(doc_tables.pick(suite, "closure/fit5"), key=lambda r: r["speed_max"])
        rows = [(r["case"], doc_tables.num(r["speed_max"]))]
        return doc_tables.markdown(("case", "X_max"), rows)

    page = (
        "intro\n<!-- generated: fastest-closure -->\nstale, typed by hand\n<!-- end generated -->\n"
    )
    new = doc_tables.regenerate(page)
    assert new.startswith("intro\n<!-- generated: fastest-closure -->\n| case | X_max |")
    assert "stale" not in new and new.endswith("<!-- end generated -->\n")
    assert doc_tables.regenerate(new) == new
    with pytest.raises(KeyError, match="no table named 'nope'"):
        doc_tables.regenerate("<!-- generated: nope -->\n<!-- end generated -->\n")
    with pytest.raises(ValueError, match="unknown sources"):
        doc_tables.table("x", "nowhere.json")(lambda data: "")


def test_the_committed_rotor_analysis_is_a_fresh_one():
    import hydrocosim

    fresh = json.loads(json.dumps(hydrocosim.rotor_analysis("table1").summary()))
    committed = json.loads((doc_tables.DATA / "rotor-table1.json").read_text())
    assert doc_tables.render("rotor-results", loaded={"rotor-table1.json": fresh}) == (
        doc_tables.render("rotor-results", loaded={"rotor-table1.json": committed})
    )


@pytest.mark.slow
def test_the_committed_suite_records_are_those_of_a_fresh_suite(tmp_path):
    """The whole bundled suite rerun (the native FMUs, which give every record to 1e-9 of the
    pythonfmu ones): every table made from it is the committed one, to the digits shown."""
    from hydrocosim.cli import main

    out = tmp_path / "suite.json"
    argv = ["suite", str(ROOT / "scenarios"), "--fmus", "native", "--jobs", "2", "--no-plots"]
    assert main([*argv, "--no-progress", "--out", str(tmp_path / "r"), "--json", str(out)]) == 0
    fresh = json.loads(out.read_text())
    committed = json.loads((doc_tables.DATA / "suite.json").read_text())
    assert [r["scenario"] for r in fresh] == [r["scenario"] for r in committed]
    compared = 0
    for name, t in doc_tables.TABLES.items():
        if t.sources == ("suite.json",):
            assert doc_tables.render(name, loaded={"suite.json": fresh}) == doc_tables.render(
                name, loaded={"suite.json": committed}
            ), name
            compared += 1
    assert compared >= 5


def test_the_history_is_in_the_changelog_only():
    """No issue numbers, review findings or before/now columns in the docs, the code or the
    tests: the repository has no tracker, and the changes are in CHANGELOG.md."""
    import re

    history = re.compile(r"\b[Ii]ssues? \d+|\b[Ff]indings? \d+|\| before \| now \|")
    found = []
    for pattern in (
        "*.md",
        "docs/*.md",
        "scenarios/**/*.md",
        "tests/*.py",
        "orchestrator/**/*.py",
        "fmus/**/*.py",
        "benchmarks/*.py",
        "benchmarks/*.md",
        "tools/**/*.py",
    ):
        for path in ROOT.glob(pattern):
            if path.name == "CHANGELOG.md" or path == Path(__file__):
                continue
            for n, line in enumerate(path.read_text().splitlines(), 1):
                if history.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()[:80]}")
    assert found == []
