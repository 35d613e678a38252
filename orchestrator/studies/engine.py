"""The study engine: runs as independent tasks on ``dask.distributed``.

A :class:`RunTask` is one run: a validated scenario (the study's inputs applied), the metrics to
keep and its run id. :func:`execute` runs it on a worker with the worker thread's
:class:`~hydrocosim.cosim.fmu_cache.FMUCache`: every FMU is extracted and loaded once per
worker thread (a worker with several threads has one FMU set per thread) and instantiated
afresh for each run, which gives the same results, bit for bit, as a fresh ``hydrocosim.run``.
A run that fails is a row with its error, never an exception; a failure whose cause lies in
the run's environment (an FMU that cannot be loaded, a file, the worker's process: anything
but bad input) is marked ``retry``, and ``--resume`` runs it again.

:class:`Engine` holds the Dask client: a :class:`distributed.LocalCluster` of ``jobs`` worker
processes with one thread each (the default; at most one per CPU this process may use, per run
to do and per :data:`WORKER_MEMORY` of available memory), an existing cluster given by its
scheduler's address, or a :class:`distributed.Client` the caller made. :meth:`Engine.run`
submits a batch of tasks (Dask keys from the run ids), stores each row as it arrives (so
nothing already computed is lost on an interrupt) and shows a progress bar. A worker that
dies mid-run has its task rescheduled by Dask on another worker; a task that loses too many
workers becomes a row with status ``lost``, which ``--resume`` runs again. A study whose
scheduler cannot be reached, or that has no worker, for ``worker_timeout`` seconds
(:data:`DEFAULT_WORKER_TIMEOUT`) stops with one line saying so (:class:`StudyStopped`), its
stored rows kept for ``--resume``. Dask's own log messages (and their tracebacks) are shown
only with ``debug``.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import importlib.util
import logging
import os
import sys
import time
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import (
    EXIT_RUN_FAILURE,
    HydrocosimError,
    InvalidConnectionError,
    ScenarioError,
    one_line,
)
from ..unit.scenario import Scenario
from .metrics import collect

DEFAULT_TIMEOUT = 10.0
"""Seconds to wait for a scheduler (``--scheduler``) before giving up."""
DEFAULT_WORKER_TIMEOUT = 60.0
"""Seconds a study waits with no worker connected, or its scheduler unreachable, before it
stops (``--worker-timeout``)."""
WORKER_MEMORY = 256 << 20
"""Memory of one worker process of a local cluster running a study [bytes] (about 220 MB
measured with the pythonfmu FMUs): ``jobs`` is bounded by the available memory over this."""
_POLL = 0.1  # seconds between looks for finished runs
_HEALTH_EVERY = 1.0  # seconds between looks at the scheduler and its workers


class StudyInterrupted(HydrocosimError):
    """A study was interrupted (Ctrl-C); its stored runs are kept for ``--resume``."""

    exit_code = EXIT_RUN_FAILURE


class StudyStopped(HydrocosimError):
    """A study stopped because its cluster is gone (no worker, or the scheduler unreachable,
    for ``worker_timeout`` seconds); its stored runs are kept for ``--resume``."""

    exit_code = EXIT_RUN_FAILURE


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask; the CPU count where there is none)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def available_memory() -> int | None:
    """Memory available for new processes [bytes] (``MemAvailable`` of ``/proc/meminfo``),
    ``None`` where unknown."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    return None


def local_workers(jobs: int | None, runs: int | None = None) -> tuple[int, str | None]:
    """Worker processes of a local cluster for ``jobs`` asked (``None``: as many as useful)
    and ``runs`` to do: at most one per usable CPU, per run and per :data:`WORKER_MEMORY` of
    available memory, at least one. Returns the number and, when fewer than ``jobs``, why."""
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ScenarioError(
            "command line", "--jobs", f"expected a whole number N >= 1 of workers, got {jobs!r}"
        )
    limits = {"CPUs this process may use": usable_cpus()}
    if runs is not None:
        limits["runs to do"] = max(1, runs)
    memory = available_memory()
    if memory is not None:
        limits[f"available memory over {WORKER_MEMORY >> 20} MiB a worker"] = max(
            1, memory // WORKER_MEMORY
        )
    n = min(limits.values())
    if jobs is not None and jobs <= n:
        return jobs, None
    binding = [f"{v} {k}" for k, v in limits.items() if v == n]
    why = f"{n} worker process{'es' if n != 1 else ''} ({', '.join(binding)})"
    return n, (None if jobs is None else f"--jobs {jobs}: {why}")


@dataclass(frozen=True)
class RunTask:
    """One run of a study."""

    run_id: str
    """Hash of the base scenario and the inputs (:func:`~hydrocosim.studies.inputs.run_id`)."""
    index: int
    """Position in the study's design."""
    scenario: Scenario
    """The scenario to run, inputs applied and validated."""
    inputs: Mapping[str, float]
    """The study's inputs of this run (by canonical name)."""
    metrics: tuple[str, ...]
    """Summary keys to keep (:func:`~hydrocosim.studies.metrics.collect`)."""
    extra: Mapping[str, Any] = field(default_factory=dict)
    """Further columns of the row (e.g. the scenario a calibration run belongs to)."""


def worker_name() -> str:
    """The Dask worker's address, or ``local:<pid>`` outside a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"local:{os.getpid()}"


def execute(task: RunTask) -> dict[str, Any]:
    """Run ``task`` in this thread (FMUs from the thread's cache) and return its row:
    the inputs, the metrics, ``status``, ``error``, ``retry``, ``wall_s`` and ``worker``."""
    from ..cosim.fmu_cache import process_fmu_cache
    from ..unit.runner import run_scenario

    t0 = time.perf_counter()
    row: dict[str, Any] = {"run_id": task.run_id, "index": task.index, **task.extra}
    row.update(task.inputs)
    row["retry"] = False
    try:
        out = run_scenario(
            task.scenario, None, None, write=False, plots=False, factory=process_fmu_cache()
        )
        row.update(collect(out.summary, task.metrics))
        row["status"] = "complete" if out.complete else "incomplete"
        row["error"] = out.error
    except (ScenarioError, InvalidConnectionError) as exc:  # bad input: the same every time
        row.update(collect({}, task.metrics))
        row["status"], row["error"] = "failed", str(exc)
    except HydrocosimError as exc:  # an FMU that cannot be loaded here, now
        row.update(collect({}, task.metrics))
        row["status"], row["error"], row["retry"] = "failed", str(exc), True
    except Exception as exc:  # the worker's environment, or a bug: the study goes on
        row.update(collect({}, task.metrics))
        row["status"], row["error"] = "failed", f"{type(exc).__name__}: {one_line(str(exc))}"
        row["retry"] = True
    row["wall_s"] = time.perf_counter() - t0
    row["worker"] = worker_name()
    return row


def _bokeh_missing() -> str | None:
    if importlib.util.find_spec("bokeh") is None:
        return "bokeh is not installed (pip install 'hydrocosim[studies]')"
    return None


class Engine:
    """Where the runs of a study go (see the module docstring).

    Parameters
    ----------
    client : distributed.Client or str, optional
        A client the caller made, or a scheduler address ``tcp://HOST:PORT``. Default: a
        :class:`distributed.LocalCluster` of ``jobs`` worker processes, started on entry and
        stopped on exit.
    jobs : int, optional
        Worker processes of the local cluster (default: one per usable CPU); bounded by the
        CPUs, ``runs`` and the available memory (:func:`local_workers`, a line says so), at
        least 1 (0 or less: :class:`ScenarioError`).
    timeout : float
        Seconds to wait for a scheduler given by address.
    progress : bool
        Show a progress bar (runs done, failures, ETA) on stderr.
    echo : callable, optional
        Where the engine's lines go (default: ``print`` to stderr).
    runs : int, optional
        Runs the study may run at once (a bound on ``jobs``).
    worker_timeout : float
        Seconds to wait with no worker connected, or the scheduler unreachable, before the
        study stops (:class:`StudyStopped`).
    debug : bool
        Show Dask's own log messages and tracebacks (hidden otherwise).
    """

    def __init__(
        self,
        client: Any = None,
        *,
        jobs: int | None = None,
        timeout: float = DEFAULT_TIMEOUT,
        progress: bool = True,
        echo: Callable[[str], None] | None = None,
        runs: int | None = None,
        worker_timeout: float = DEFAULT_WORKER_TIMEOUT,
        debug: bool = False,
    ) -> None:
        self._given = client
        self.jobs = jobs
        if client is None:  # checked now, before anything is prepared or started
            local_workers(jobs, runs)
        elif jobs is not None:
            local_workers(jobs)  # a bad value is refused even where it is not used
        if not (worker_timeout > 0.0):
            raise ScenarioError(
                "command line", "--worker-timeout", f"expected S > 0 s, got {worker_timeout}"
            )
        self.runs = runs
        self.timeout = timeout
        self.worker_timeout = float(worker_timeout)
        self.debug = debug
        self.progress = progress
        self.echo = echo or (lambda text: print(text, file=sys.stderr))
        self.client: Any = None
        """The :class:`distributed.Client` while the engine is open."""
        self.cluster: Any = None
        """The local cluster the engine started, if it did."""
        self._owns_client = False
        self._quiet: Any = None

    # -- life cycle ------------------------------------------------------------------------
    def __enter__(self) -> Engine:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Connect to (or start) the cluster and print where the dashboard is."""
        from distributed import Client, LocalCluster

        if self.client is not None:
            return
        if not self.debug and self._quiet is None:
            self._quiet = quiet_dask()
            self._quiet.__enter__()
        given = self._given
        if given is not None and not isinstance(given, str):
            self.client = given
        elif isinstance(given, str):
            try:
                self.client = Client(given, timeout=f"{self.timeout}s", set_as_default=False)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ScenarioError(
                    "command line",
                    "--scheduler",
                    f"cannot reach the scheduler {given} within {self.timeout:g} s "
                    f"({type(exc).__name__}: {one_line(str(exc))})",
                ) from None
            self._owns_client = True
        else:
            jobs, why = local_workers(self.jobs, self.runs)
            if why is not None:
                self.echo(why)
            # the scheduler's HTTP server (the dashboard, with bokeh) on a free local port
            dashboard = "127.0.0.1:0"
            self.cluster = LocalCluster(
                n_workers=jobs,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=dashboard,
                silence_logs=logging.ERROR,
            )
            self.client = Client(self.cluster, set_as_default=False)
            self._owns_client = True
        self.echo(f"cluster: {self.where()}; dashboard: {self.dashboard()}")

    def close(self) -> None:
        """Close the client and stop the local cluster, if the engine made them."""
        client, self.client = self.client, None
        if client is not None and self._owns_client:
            with contextlib.suppress(Exception):
                # a scheduler that is gone does not answer: do not wait for it
                client.close(timeout=2 if client.status != "running" else "10s")
        cluster, self.cluster = self.cluster, None
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()
        self._owns_client = False
        quiet, self._quiet = self._quiet, None
        if quiet is not None:
            quiet.__exit__(None, None, None)

    def where(self) -> str:
        """The scheduler and its workers, one line."""
        info = self.client.scheduler_info()
        n = len(info.get("workers", {}))
        kind = "local cluster" if self.cluster is not None else "scheduler"
        return f"{kind} {info.get('address', '?')} with {n} worker{'s' if n != 1 else ''}"

    def dashboard(self) -> str:
        """The dashboard's address, or ``not available (reason)``."""
        missing = _bokeh_missing()
        # a cluster in this process (ours, or a caller's LocalCluster): bokeh here decides
        local = self.cluster is not None or getattr(self.client, "cluster", None) is not None
        if local and missing is not None:
            return f"not available ({missing})"
        services = self.client.scheduler_info().get("services", {})
        if "dashboard" not in services:
            return "not available (the scheduler runs without a dashboard)"
        link = str(self.client.dashboard_link)
        if local:
            return link
        # a scheduler started with --no-dashboard still serves HTTP, without the pages
        import urllib.error
        import urllib.request

        try:
            with urllib.request.urlopen(link, timeout=2.0):
                return link
        except urllib.error.HTTPError as exc:
            if exc.code == 404:
                return "not available (the scheduler runs without a dashboard)"
            return f"{link} (answers HTTP {exc.code})"
        except (OSError, ValueError) as exc:
            return f"{link} (not reachable from here: {one_line(str(exc))})"

    def n_workers(self) -> int:
        """Workers connected now."""
        return len(self.client.scheduler_info().get("workers", {}))

    # -- batches ---------------------------------------------------------------------------
    def run(
        self,
        tasks: Sequence[RunTask],
        on_row: Callable[[dict[str, Any]], None],
        *,
        label: str = "runs",
        session: str | None = None,
    ) -> list[dict[str, Any]]:
        """Run ``tasks`` on the cluster; each row goes to ``on_row`` as soon as it arrives.

        Returns the rows in arrival order. Ctrl-C cancels what is left and raises
        :class:`StudyInterrupted` (the rows already passed to ``on_row`` are kept)."""
        from distributed import as_completed
        from tqdm import tqdm

        if not tasks:
            return []
        if self.client is None:
            self.start()
        session = session or uuid.uuid4().hex[:12]
        futures = self.client.map(
            execute,
            list(tasks),
            # one key per run and session: a key cancelled by an interrupt is never reused
            key=[f"hydrocosim-run-{t.run_id}-{session}" for t in tasks],
            pure=False,
        )
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        rows: list[dict[str, Any]] = []
        failures = 0
        bar = tqdm(
            total=len(tasks), unit="run", desc=label, file=sys.stderr, disable=not self.progress
        )
        pending = as_completed(futures, loop=self.client.loop)
        unhealthy_since: float | None = None
        next_look = time.monotonic() + _HEALTH_EVERY
        try:
            while not pending.is_empty():
                if not pending.has_ready():
                    time.sleep(_POLL)
                    now = time.monotonic()
                    if now < next_look:
                        continue
                    next_look = now + _HEALTH_EVERY
                    problem = self.health()
                    if problem is None:
                        unhealthy_since = None
                    elif unhealthy_since is None:
                        unhealthy_since = now
                    elif now - unhealthy_since >= self.worker_timeout:
                        with contextlib.suppress(Exception):
                            self.client.cancel(futures)
                        raise self._stopped(
                            f"{problem} for {self.worker_timeout:g} s (--worker-timeout)",
                            len(rows), len(tasks), label,
                        )  # fmt: skip
                    continue
                for future in pending.next_batch(block=False):
                    task = by_key[future.key]
                    try:
                        row = future.result()
                    except Exception as exc:  # KilledWorker: the task lost too many workers
                        if future.status == "cancelled":  # by the client: its scheduler is gone
                            raise self._stopped(
                                f"the connection to the scheduler {self._address()} was lost",
                                len(rows), len(tasks), label,
                            ) from None  # fmt: skip
                        row = lost_row(task, exc)
                    finally:
                        future.release()
                    row["session"] = session
                    row["finished"] = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
                    on_row(row)
                    rows.append(row)
                    if row["status"] != "complete":
                        failures += 1
                    bar.update(1)
                    bar.set_postfix(failed=failures, refresh=False)
        except KeyboardInterrupt:
            with contextlib.suppress(Exception):
                self.client.cancel(futures)
            raise StudyInterrupted(
                f"interrupted: {len(rows)} of {len(tasks)} {label} of this session stored"
            ) from None
        finally:
            bar.close()
        return rows

    def _address(self) -> str:
        return str(getattr(getattr(self.client, "scheduler", None), "address", None) or "?")

    @staticmethod
    def _stopped(problem: str, done: int, total: int, label: str) -> StudyStopped:
        return StudyStopped(
            f"{problem}: {done} of {total} {label} of this session stored; start the cluster "
            "(its scheduler and workers) again and continue with --resume"
        )

    def health(self) -> str | None:
        """``None`` while the scheduler answers and has a worker; else what is wrong (one
        line). Never waits more than a few seconds."""
        address = self._address()
        if self.client.status != "running":
            return f"the scheduler {address} cannot be reached"
        try:
            n = len(self.client.sync(self.client.scheduler.ncores, callback_timeout=5))
        except Exception:  # no answer within the callback timeout, or the connection broke
            return f"the scheduler {address} does not answer"
        if n == 0:
            return f"no worker is connected to the scheduler {address}"
        return None


@contextlib.contextmanager
def quiet_dask() -> Iterator[None]:
    """Hide the log messages (and tracebacks) of Dask, tornado and asyncio while active: the
    study says in one line what went wrong; ``--debug`` shows them."""
    names = ("distributed", "dask", "tornado", "asyncio", "bokeh")
    found = [n for n in logging.root.manager.loggerDict if n.split(".")[0] in names]
    loggers = [logging.getLogger(n) for n in {*names, *found}]
    saved = [(lg, lg.level, lg.disabled) for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level, disabled in saved:
            lg.setLevel(level)
            lg.disabled = disabled


def lost_row(task: RunTask, exc: BaseException) -> dict[str, Any]:
    """The row of a task whose result never came (its workers died, or Dask failed)."""
    row: dict[str, Any] = {"run_id": task.run_id, "index": task.index, **task.extra}
    row.update(task.inputs)
    row.update(collect({}, task.metrics))
    row["status"] = "lost"
    row["error"] = f"{type(exc).__name__}: {one_line(str(exc))}"
    row["retry"] = True
    row["wall_s"] = None
    row["worker"] = None
    return row
