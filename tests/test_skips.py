"""A skip is allowed only for a reason tests/allowed_skips.txt lists; where skips are checked
(``.ci/run``) any other skip fails the run."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from skips import ALLOWED, CHECK, allowed_reasons, unexpected

ROOT = Path(__file__).parents[1]
TESTS = """
import pytest


def test_passes():
    assert True


def test_skips_for_the_platform():
    pytest.skip("needs os.fork")


def test_skips_for_a_missing_tool():
    pytest.skip({reason!r})
"""


def _run(tmp_path: Path, reason: str, check: bool) -> subprocess.CompletedProcess[str]:
    """pytest over a file of three tests, with the project's tests/conftest.py as a plugin."""
    (tmp_path / "test_three.py").write_text(TESTS.format(reason=reason))
    env = {**os.environ, "PYTHONPATH": str(ROOT / "tests")}
    env.pop(CHECK, None)
    if check:
        env[CHECK] = "1"
    command = [sys.executable, "-m", "pytest", "-q", "-p", "conftest", "-p", "no:cacheprovider"]
    return subprocess.run(
        [*command, "-p", "no:randomly", "test_three.py"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_allowed_reasons_are_the_platforms_only():
    allowed = allowed_reasons()
    assert allowed and ALLOWED.exists()
    skips = [
        ("a", "needs os.fork"),
        ("b", "no SIGHUP on this platform"),
        ("c", "needs wine64 (apt-get install wine64) and mingw-w64"),
        ("d", "needs hydrocosim[interop] (pip install '.[interop]'): ecospy not installed"),
        ("e", "FMUs not available: gcc failed"),
    ]
    assert [node for node, _ in unexpected(skips, allowed)] == ["c", "d", "e"]


def test_ci_checks_the_skips():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert f"export {CHECK}=1" in ci
    assert ci.index(f"export {CHECK}=1") < ci.index("python -m pytest -q")


@pytest.mark.parametrize("check", [False, True])
def test_an_unexpected_skip_fails_the_checked_run_and_is_named(tmp_path, check):
    run = _run(tmp_path, "needs wine64: missing", check)
    assert "1 passed, 2 skipped" in run.stdout, run.stdout + run.stderr
    named = "UNEXPECTED SKIP test_three.py::test_skips_for_a_missing_tool: needs wine64: missing"
    assert (named in run.stdout) is check, run.stdout
    assert "test_skips_for_the_platform" not in run.stdout.split("UNEXPECTED", 1)[-1]
    assert run.returncode == (1 if check else 0), run.stdout + run.stderr


def test_allowed_skips_pass_the_checked_run(tmp_path):
    run = _run(tmp_path, "no SIGHUP on this platform", check=True)
    assert run.returncode == 0 and "UNEXPECTED" not in run.stdout, run.stdout + run.stderr
