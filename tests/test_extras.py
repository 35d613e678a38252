"""A test of an optional extra is skipped only where the extra is absent, the summary names it,
and where every extra is meant to be there (CI) its absence fails instead."""

from __future__ import annotations

import pytest
from extras import EXTRAS, REASON, STRICT, absent_reason, importorskip, missing, summary_lines


def test_the_summary_names_each_missing_extra_and_its_count():
    reasons = [
        REASON.format(extra="crosscheck", missing="ross"),
        REASON.format(extra="crosscheck", missing="rthym_moc"),
        REASON.format(extra="studies", missing="dask"),
        "needs os.fork",  # not an extra's
    ]
    lines = summary_lines(reasons)
    assert lines == [
        "SKIPPED 2: hydrocosim[crosscheck] is not installed (pip install '.[crosscheck]' "
        "runs them)",
        "SKIPPED 1: hydrocosim[studies] is not installed (pip install '.[studies]' runs them)",
    ]


def test_a_missing_extra_skips_but_fails_where_every_extra_must_be(monkeypatch):
    monkeypatch.setitem(EXTRAS, "nowhere", ("no_such_package_xyz",))
    assert missing("nowhere") == ["no_such_package_xyz"]
    monkeypatch.delenv(STRICT, raising=False)
    with pytest.raises(pytest.skip.Exception, match=r"needs hydrocosim\[interop\]"):
        importorskip("no_such_package_xyz", "interop")
    monkeypatch.setenv(STRICT, "1")
    with pytest.raises(pytest.fail.Exception, match="says every extra is installed"):
        absent_reason("nowhere", ["no_such_package_xyz"])


def test_every_extra_of_the_tests_is_an_extra_of_the_project():
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    extras = project["project"]["optional-dependencies"]
    assert set(EXTRAS) <= set(extras)
    assert "ross-rotordynamics" not in " ".join(extras["test"])  # the test extra stays light
    (everything,) = extras["all"]  # "hydrocosim[test,crosscheck,...]": what .ci/run installs
    assert set(extras) - {"all", "fmi3"} == set(everything.split("[")[1].rstrip("]").split(","))


def test_the_readmes_two_commands_and_what_ci_runs():
    import re
    from pathlib import Path

    root = Path(__file__).parents[1]
    readme = (root / "README.md").read_text()
    assert len(readme.splitlines()) < 200
    blocks = re.findall(r"^```bash\n(.*?)^```$", readme, re.M | re.S)
    install, test = blocks[0].strip(), blocks[1].strip()
    assert 'pip install ".[test]"' in install and "hydrocosim run scenarios/" in install
    assert test == "python -m pytest -q"
    ci = (root / ".ci" / "run").read_text().splitlines()
    assert test in ci  # CI runs the README's test command, with every extra and strictly
    assert 'python -m pip install -q ".[all]"' in ci and f"export {STRICT}=1" in ci
    assert any("chromium" in line and "need+=" in line for line in ci)
