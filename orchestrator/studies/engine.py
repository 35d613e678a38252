"""The study engine: runs as independent tasks on ``dask.distributed``.

A :class:`RunTask` is one run: a validated scenario (the study's inputs applied), the metrics to
keep and its run id. :func:`execute` runs it on a worker with the worker process's
:class:`~hydrocosim.cosim.fmu_cache.FMUCache`: every FMU is extracted and loaded once per
process and instantiated afresh for each run, which gives the same results, bit for bit, as a
fresh ``hydrocosim.run``. A run that fails is a row with its error, never an exception.

:class:`Engine` holds the Dask client: a :class:`distributed.LocalCluster` of ``jobs`` worker
processes with one thread each (the default), an existing cluster given by its scheduler's
address, or a :class:`distributed.Client` the caller made. :meth:`Engine.run` submits a batch
of tasks (Dask keys from the run ids), stores each row as it arrives (so nothing already
computed is lost on an interrupt) and shows a progress bar. A worker that dies mid-run has its
task rescheduled by Dask on another worker; a task that loses too many workers becomes a row
with status ``lost``, which ``--resume`` runs again.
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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import EXIT_RUN_FAILURE, HydrocosimError, ScenarioError, one_line
from ..unit.scenario import Scenario
from .metrics import collect

DEFAULT_TIMEOUT = 10.0
"""Seconds to wait for a scheduler (``--scheduler``) before giving up."""


class StudyInterrupted(HydrocosimError):
    """A study was interrupted (Ctrl-C); its stored runs are kept for ``--resume``."""

    exit_code = EXIT_RUN_FAILURE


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
    """Run ``task`` in this process (FMUs from the process's cache) and return its row:
    the inputs, the metrics, ``status``, ``error``, ``wall_s`` and ``worker``."""
    from ..cosim.fmu_cache import process_fmu_cache
    from ..unit.runner import run_scenario

    t0 = time.perf_counter()
    row: dict[str, Any] = {"run_id": task.run_id, "index": task.index, **task.extra}
    row.update(task.inputs)
    try:
        out = run_scenario(
            task.scenario, None, None, write=False, plots=False, factory=process_fmu_cache()
        )
        row.update(collect(out.summary, task.metrics))
        row["status"] = "complete" if out.complete else "incomplete"
        row["error"] = out.error
    except HydrocosimError as exc:
        row.update(collect({}, task.metrics))
        row["status"], row["error"] = "failed", str(exc)
    except Exception as exc:  # a bug: the study goes on, the row says what happened
        row.update(collect({}, task.metrics))
        row["status"], row["error"] = "failed", f"{type(exc).__name__}: {one_line(str(exc))}"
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
        Worker processes of the local cluster (default: the CPU count).
    timeout : float
        Seconds to wait for a scheduler given by address.
    progress : bool
        Show a progress bar (runs done, failures, ETA) on stderr.
    echo : callable, optional
        Where the engine's lines go (default: ``print`` to stderr).
    """

    def __init__(
        self,
        client: Any = None,
        *,
        jobs: int | None = None,
        timeout: float = DEFAULT_TIMEOUT,
        progress: bool = True,
        echo: Callable[[str], None] | None = None,
    ) -> None:
        self._given = client
        self.jobs = jobs
        self.timeout = timeout
        self.progress = progress
        self.echo = echo or (lambda text: print(text, file=sys.stderr))
        self.client: Any = None
        """The :class:`distributed.Client` while the engine is open."""
        self.cluster: Any = None
        """The local cluster the engine started, if it did."""
        self._owns_client = False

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
            jobs = self.jobs or os.cpu_count() or 1
            if jobs < 1:
                raise ScenarioError("command line", "--jobs", f"expected N >= 1, got {jobs}")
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
                client.close()
        cluster, self.cluster = self.cluster, None
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()
        self._owns_client = False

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
        try:
            for future in as_completed(futures, loop=self.client.loop):
                task = by_key[future.key]
                try:
                    row = future.result()
                except Exception as exc:  # KilledWorker: the task lost too many workers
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


def lost_row(task: RunTask, exc: BaseException) -> dict[str, Any]:
    """The row of a task whose result never came (its workers died, or Dask failed)."""
    row: dict[str, Any] = {"run_id": task.run_id, "index": task.index, **task.extra}
    row.update(task.inputs)
    row.update(collect({}, task.metrics))
    row["status"] = "lost"
    row["error"] = f"{type(exc).__name__}: {one_line(str(exc))}"
    row["wall_s"] = None
    row["worker"] = None
    return row
