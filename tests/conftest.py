"""Shared fixtures: the FMUs built once per test session into a temporary folder.

The tests write only under temporary folders: the FMU cache (``HYDROCOSIM_FMU_DIR``) and
hypothesis's example database (``HYPOTHESIS_STORAGE_DIRECTORY``) are folders of this session
unless the caller set them, and pytest's cache is off (``pyproject.toml``), so that nothing
lands in the source tree or the user's cache.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

if not os.environ.get("HYDROCOSIM_FMU_DIR"):
    _CACHE = tempfile.mkdtemp(prefix="hydrocosim-test-fmus-")
    os.environ["HYDROCOSIM_FMU_DIR"] = _CACHE
    atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)

if not os.environ.get("HYDROCOSIM_CACHE_DIR"):
    # the master's compiled step loop (hydrocosim.cosim.step_kernel) is kept there
    _KERNELS = tempfile.mkdtemp(prefix="hydrocosim-test-cache-")
    os.environ["HYDROCOSIM_CACHE_DIR"] = _KERNELS
    atexit.register(shutil.rmtree, _KERNELS, ignore_errors=True)

if not os.environ.get("HYPOTHESIS_STORAGE_DIRECTORY"):
    # hypothesis keeps its example database in ./.hypothesis unless told otherwise
    _HYPOTHESIS = tempfile.mkdtemp(prefix="hydrocosim-test-hypothesis-")
    os.environ["HYPOTHESIS_STORAGE_DIRECTORY"] = _HYPOTHESIS
    atexit.register(shutil.rmtree, _HYPOTHESIS, ignore_errors=True)


def _interrupts_as_in_a_terminal() -> None:
    """Started in the background (``nohup``, ``cmd &`` of a script), a process inherits
    SIGINT and SIGHUP ignored, and hydrocosim rightly leaves an ignored signal ignored: the
    tests of Ctrl-C, SIGHUP and the studies' interrupts need Python's handlers of a process
    started in a terminal, so the session begins with them."""
    import signal

    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    for name in ("SIGHUP", "SIGTERM"):
        number = getattr(signal, name, None)
        if number is not None and signal.getsignal(number) is signal.SIG_IGN:
            signal.signal(number, signal.SIG_DFL)


def pytest_configure(config):
    _interrupts_as_in_a_terminal()
    config.addinivalue_line(
        "markers", "extra(name): needs the optional extra hydrocosim[name] (tests/extras.py)"
    )


_SKIPPED: list[tuple[str, str]] = []
"""(test, reason) of every skip of this session, tests and whole modules."""


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    from skips import reason_of

    if report.skipped and not hasattr(report, "wasxfail"):
        _SKIPPED.append((report.nodeid, reason_of(report)))


def pytest_collectreport(report: pytest.CollectReport) -> None:
    from skips import reason_of

    if report.skipped:
        _SKIPPED.append((report.nodeid, reason_of(report)))


def _unexpected_skips() -> list[tuple[str, str]]:
    """The skips tests/allowed_skips.txt does not allow, where ``HYDROCOSIM_CHECK_SKIPS=1``."""
    from skips import CHECK, allowed_reasons, unexpected

    return unexpected(_SKIPPED, allowed_reasons()) if os.environ.get(CHECK) == "1" else []


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """An unexpected skip fails the run (``.ci/run``): a skip must never turn CI green."""
    if _unexpected_skips() and session.exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """Name every extra whose absence skipped tests (tests/extras.py), with the count and the
    command that installs it, so that a skip is never mistaken for a pass; and, where skips
    are checked, every skip tests/allowed_skips.txt does not allow."""
    from extras import summary_lines

    reasons = [
        r.longrepr[2] if isinstance(r.longrepr, tuple) else str(r.longrepr)
        for r in terminalreporter.stats.get("skipped", [])
    ]
    for line in summary_lines(reasons):
        terminalreporter.write_line(line, yellow=True)
    for node, reason in _unexpected_skips():
        terminalreporter.write_line(
            f"UNEXPECTED SKIP {node}: {reason} (not in tests/allowed_skips.txt)", red=True
        )


@pytest.fixture(scope="session", autouse=True)
def only_the_hydrocosim_namespace():
    """The tests import the installed package ``hydrocosim``, never the source folders
    ``fmus``/``orchestrator`` as top-level packages (two copies of a module break
    ``isinstance`` and hide an install that lacks a file)."""
    yield
    stray = sorted(
        m
        for m in sys.modules
        if m in ("fmus", "orchestrator") or m.startswith(("fmus.", "orchestrator."))
    )
    assert not stray, f"tests imported source folders as packages: {stray}"


@pytest.fixture(scope="session")
def built_fmus() -> dict[str, Path]:
    """The pythonfmu FMI 2.0 FMUs built from the current sources, once per session, into the
    session's FMU cache (where a run without ``fmu_paths`` finds them too). The one way the tests
    get them: a build error is an error of every test that needs them, never a skip."""
    from hydrocosim.fmus.build import ensure_fmus

    return ensure_fmus()


@pytest.fixture(scope="session")
def built_fmus3() -> dict[str, Path]:
    """The pythonfmu3 (FMI 3.0) FMUs, as :func:`built_fmus`; they need the extra ``interop``
    (skipped without it, failing under ``HYDROCOSIM_REQUIRE_EXTRAS=1``, tests/extras.py)."""
    from extras import importorskip

    importorskip("pythonfmu3", "interop")
    from hydrocosim.fmus.build import ensure_fmus

    return ensure_fmus(fmi_version=3)


@pytest.fixture(scope="session")
def native_fmus() -> dict[str, Path]:
    """The native FMI 2.0 FMUs, in the session's FMU cache (where ``[fmus] kind = "native"``
    finds them too)."""
    from hydrocosim.fmus.native import ensure_native_fmus

    return ensure_native_fmus()


@pytest.fixture(scope="session")
def native_fmus3() -> dict[str, Path]:
    """The native FMI 3.0 FMUs, in the session's FMU cache."""
    from hydrocosim.fmus.native import ensure_native_fmus

    return ensure_native_fmus(fmi_version=3)


@pytest.fixture(scope="session")
def native_host(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """tests/native_host/host.c compiled with the system C compiler."""
    from native_support import compile_host

    return compile_host(tmp_path_factory.mktemp("host"))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Skip the tests of an extra that is not installed (tests/extras.py). With
    ``HYDROCOSIM_TEST_SANITIZE=1`` (``.ci/run``'s sanitizer pass) only the tests that run FMUs
    in the C host (fixture ``native_host``) are run: the host and the FMU binaries it loads are
    then compiled with ASan and UBSan (tests/native_support.py); an FMU loaded into Python
    cannot be."""
    from extras import absent_reason, missing

    for item in items:
        for mark in item.iter_markers("extra"):
            absent = missing(mark.args[0])
            if absent:
                item.add_marker(pytest.mark.skip(reason=absent_reason(mark.args[0], absent)))
    if os.environ.get("HYDROCOSIM_TEST_SANITIZE") != "1":
        return
    keep = [i for i in items if "native_host" in getattr(i, "fixturenames", ())]
    dropped = [i for i in items if i not in keep]
    if dropped:
        config.hook.pytest_deselected(items=dropped)
        items[:] = keep
