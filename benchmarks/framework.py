"""What every benchmark section shares: the context a measurement gets, the section and target
records, the number format of the table, and the timing of a fresh process.

A section (:class:`Section`) is one group of JSON keys: a function that measures and writes its
keys into the results, a function that makes its rows of the table, and its targets. Each lives
in the module of its benchmark; ``run.py`` lists them in :data:`run.SECTIONS`.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CLI = "from hydrocosim.cli import main; raise SystemExit(main())"
"""A fresh ``hydrocosim`` process: ``python -c CLI ARGS...``."""

Row = tuple[str, str, str]
"""A line of the table: label, first column, second column."""


@dataclass
class Context:
    """What every section's measurement gets: the options, the results so far, a scratch
    folder, and the trivial-FMU loop's size."""

    args: argparse.Namespace
    res: dict[str, Any]
    tmp: Path
    steps: int
    repeat: int

    @property
    def repeats(self) -> int:
        """Repetitions of a whole run (1 with ``--quick``)."""
        return 1 if self.args.quick else 3


@dataclass(frozen=True)
class Target:
    """A target on one JSON key: ``label`` in the table, ``ok(value)`` whether it is met."""

    label: str
    key: str
    ok: Callable[[float], bool]


@dataclass(frozen=True)
class Section:
    """One group of benchmark keys."""

    name: str
    """``--no-<name>`` skips it."""
    help: str
    measure: Callable[[Context], None]
    """Measures, writing its keys into ``ctx.res``."""
    rows: Callable[[dict[str, Any]], list[Row]]
    """Its rows of the table (none if it was not measured)."""
    targets: tuple[Target, ...] = field(default=())
    quick: bool = True
    """Runs with ``--quick``."""


def fmt(v: Any, unit: str = "", digits: int = 3) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, float):
        return f"{v:.{digits}g}{unit}"
    return f"{v}{unit}"


def ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or b <= 0:
        return None
    return a / b


def peak_rss(args: list[str], timeout: float = 1800.0) -> dict[str, Any]:
    """Run a command: wall time [s], exit status, and the peak resident set size [MB] of the
    largest process of its tree (``wait4``: the process and its waited-for descendants)."""
    with tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=err)
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() - t0 > timeout:
                proc.kill()
            time.sleep(0.005)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        tail = err.read().decode("utf-8", "replace").strip()[-400:]
    # ru_maxrss: kB on Linux, bytes on macOS
    rss_mb = usage.ru_maxrss / 1024 if sys.platform != "darwin" else usage.ru_maxrss / 1024**2
    return {"wall_s": wall, "returncode": proc.returncode, "peak_rss_mb": rss_mb, "tail": tail}


def cli_process(*arguments: str) -> dict[str, Any]:
    """A fresh ``hydrocosim ARGUMENTS...`` process: wall time [s], exit status, peak RSS [MB]
    (:func:`peak_rss`)."""
    return peak_rss([sys.executable, "-c", CLI, *arguments])
