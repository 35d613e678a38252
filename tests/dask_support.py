"""A real ``dask.distributed`` cluster for the study tests: a ``dask scheduler`` and ``dask
worker`` processes started on 127.0.0.1 as subprocesses (one thread each unless asked, no
dashboard, a bounded lifetime), each in a process group of its own so that it can be killed
whole; and the study CLI run as a subprocess."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

LIFETIME_S = 600
"""No process of a test cluster outlives this, whatever happens to the test."""


def _dask(*args: str) -> list[str]:
    exe = Path(sys.executable).with_name("dask")
    return [str(exe), *args] if exe.exists() else [sys.executable, "-m", "dask", *args]


def _stop(proc: subprocess.Popen) -> None:
    """Stop a process started with ``start_new_session``: its whole group."""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
    else:  # the leader is gone: make sure its group is too
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)


class SubprocessCluster:
    """A scheduler and workers on 127.0.0.1 (see the module docstring)."""

    def __init__(self, folder: Path, n_workers: int = 2, nthreads: int = 1) -> None:
        self.folder = folder
        self.scheduler_file = folder / "scheduler.json"
        self.procs: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []
        self.n_workers = n_workers
        self.nthreads = nthreads
        self.address = ""

    def _popen(self, args: list[str], log: str) -> subprocess.Popen:
        fh = (self.folder / log).open("wb")
        proc = subprocess.Popen(
            args, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True, env=os.environ.copy()
        )
        fh.close()
        self.procs.append(proc)
        return proc

    def start(self, timeout: float = 60.0) -> SubprocessCluster:
        self._popen(
            _dask(
                "scheduler",
                "--host", "127.0.0.1",
                "--port", "0",
                "--no-dashboard",
                "--scheduler-file", str(self.scheduler_file),
                "--idle-timeout", str(LIFETIME_S),
            ),
            "scheduler.log",
        )  # fmt: skip
        deadline = time.monotonic() + timeout
        while not self.scheduler_file.exists():
            if time.monotonic() > deadline:
                raise TimeoutError(f"no scheduler after {timeout} s: {self.log('scheduler')}")
            time.sleep(0.1)
        time.sleep(0.2)  # written, maybe not yet complete
        self.address = json.loads(self.scheduler_file.read_text())["address"]
        for i in range(self.n_workers):
            self.add_worker(i)
        self.wait_for_workers(self.n_workers, deadline - time.monotonic())
        return self

    def add_worker(self, i: int) -> subprocess.Popen:
        proc = self._popen(
            _dask(
                "worker", self.address,
                "--nthreads", str(self.nthreads),
                "--no-nanny",
                "--no-dashboard",
                "--host", "127.0.0.1",
                "--name", f"w{i}",
                "--lifetime", f"{LIFETIME_S}s",
                "--death-timeout", "30s",
            ),
            f"worker-{i}.log",
        )  # fmt: skip
        self.workers.append(proc)
        return proc

    def wait_for_workers(self, n: int, timeout: float) -> None:
        from distributed import Client

        with Client(self.address, timeout="20s", set_as_default=False) as client:
            client.wait_for_workers(n, timeout=max(timeout, 5.0))

    def kill_worker(self, i: int) -> None:
        """Kill worker ``i`` at once (SIGKILL to its process group): no clean shutdown."""
        proc = self.workers[i]
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)

    def kill_scheduler(self) -> None:
        """Kill the scheduler at once (SIGKILL to its process group)."""
        proc = self.procs[0]
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)

    def log(self, name: str) -> str:
        path = self.folder / f"{name}.log"
        return path.read_text(errors="replace")[-2000:] if path.exists() else ""

    def stop(self) -> None:
        for proc in reversed(self.procs):
            _stop(proc)


@contextlib.contextmanager
def running_cluster(
    folder: Path, n_workers: int = 2, nthreads: int = 1
) -> Iterator[SubprocessCluster]:
    """A started :class:`SubprocessCluster` (``nthreads`` threads per worker), stopped (every
    process group) on exit, also on failure."""
    folder.mkdir(parents=True, exist_ok=True)
    cluster = SubprocessCluster(folder, n_workers, nthreads)
    try:
        yield cluster.start()
    finally:
        cluster.stop()


def study_cli(*args: str, log: Path) -> subprocess.Popen:
    """``hydrocosim ARGS`` in a subprocess of its own process group (stdout+stderr to
    ``log``)."""
    fh = log.open("wb")
    proc = subprocess.Popen(
        [sys.executable, "-m", "hydrocosim.cli", *args],
        stdout=fh,
        stderr=subprocess.STDOUT,
        start_new_session=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    fh.close()
    return proc


def wait_for_files(folder: Path, n: int, proc: subprocess.Popen, timeout: float) -> int:
    """Wait until ``folder`` holds at least ``n`` ``*.parquet`` files (or ``proc`` ends)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        count = len(list(folder.glob("*.parquet"))) if folder.is_dir() else 0
        if count >= n or proc.poll() is not None:
            return count
        time.sleep(0.05)
    raise TimeoutError(f"fewer than {n} files in {folder} after {timeout} s")
