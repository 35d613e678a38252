"""(e) The study engine: runs per second of a 30-s closure case with 1 and 2 Dask workers, and
its per-run overhead over a bare ``hydrocosim.run``, measured side by side in one process.

* bare: ``hydrocosim.run(case)`` in this process, one run after another (each run extracts and
  loads its FMUs, as a user's loop does);
* engine: a :class:`hydrocosim.Sweep` of the same case with ``T_w`` varied by parts in 1e9
  (distinct runs of equal cost), on a ``LocalCluster`` of 1 or 2 worker processes (one thread
  each) that was started and warmed up (one run per worker) before the clock starts; the
  timing covers ``Sweep.run``: tasks, FMU reuse on the workers, rows written to a Parquet
  dataset, the consolidated table.

Rounds alternate bare and engine so that a change of the machine's load hits both.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from framework import ROOT, Context, Row, Section, Target, fmt


def _warm(case: str, end: float | None) -> None:
    """Run once on a worker: imports, FMUs loaded into the worker's cache."""
    from hydrocosim.cosim.simulators import process_fmu_cache
    from hydrocosim.unit.runner import run_scenario

    overrides = {"scenario.end_time": min(end or 1.0, 1.0)}
    run_scenario(case, overrides, write=False, plots=False, factory=process_fmu_cache())


def measure(case: Path, runs: int = 8, rounds: int = 2, end: float | None = None) -> dict[str, Any]:
    """Runs per second with 1 and 2 workers, bare seconds per run and the engine overhead."""
    from distributed import Client, LocalCluster

    import hydrocosim
    from hydrocosim.fmus.build import ensure_fmus

    ensure_fmus()
    overrides = {"scenario.end_time": end} if end is not None else {}
    vary = {"T_w": [2.0 * (1 + 1e-9 * i) for i in range(runs)]}

    def bare() -> float:
        t0 = time.perf_counter()
        for w in vary["T_w"]:
            hydrocosim.run(case, overrides=overrides, plots=False, T_w=w)
        return (time.perf_counter() - t0) / runs

    def engine(client: Any, folder: Path, n: int) -> float:
        study = hydrocosim.Sweep(case, vary=vary, overrides=overrides)
        t0 = time.perf_counter()
        frame = study.run(client, out=folder, progress=False, plots=False, echo=lambda s: None)
        wall = time.perf_counter() - t0
        assert (frame["status"] == "complete").all(), frame["error"].dropna().tolist()
        on_worker[n].append(float(frame["wall_s"].median()))
        return wall

    out: dict[str, Any] = {"case": str(case), "runs": runs, "rounds": rounds, "end_time": end}
    load_start = os.getloadavg() if hasattr(os, "getloadavg") else None
    bare_s: list[float] = []
    walls: dict[int, list[float]] = {1: [], 2: []}
    on_worker: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="hydrocosim_bench_studies_") as tmp:
        hydrocosim.run(case, overrides=overrides, plots=False)  # warm this process
        clusters = {}
        try:
            for n in (1, 2):
                cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    host="127.0.0.1",
                    dashboard_address="127.0.0.1:0",
                )
                client = Client(cluster, set_as_default=False)
                client.run(_warm, str(case), end)
                clusters[n] = (cluster, client)
            for r in range(rounds):
                bare_s.append(bare())
                for n in (1, 2):
                    walls[n].append(engine(clusters[n][1], Path(tmp) / f"r{r}-{n}", n))
        finally:
            for cluster, client in clusters.values():
                client.close()
                cluster.close()
    t_bare = min(bare_s)
    per_run_1 = min(walls[1]) / runs
    out.update(
        bare_s_per_run=t_bare,
        bare_s_per_run_all=bare_s,
        engine_wall_s_1=walls[1],
        engine_wall_s_2=walls[2],
        study_runs_per_s_1=runs / min(walls[1]),
        study_runs_per_s_2=runs / min(walls[2]),
        bare_runs_per_s=1.0 / t_bare,
        study_overhead=per_run_1 / t_bare - 1.0,
        study_overhead_median=statistics.median(w / runs for w in walls[1])
        / statistics.median(bare_s)
        - 1.0,
    )
    out["study_scaling"] = out["study_runs_per_s_2"] / out["study_runs_per_s_1"]
    # what bounds the scaling: the wall time of one run on a worker (median) with 1 and with
    # 2 workers busy; on an otherwise idle 2-core machine they are equal, and a ratio above 1
    # is the CPU the two workers did not get (other processes, a shared core)
    out["worker_s_per_run_1"] = min(on_worker[1])
    out["worker_s_per_run_2"] = min(on_worker[2])
    out["per_run_slowdown_2"] = out["worker_s_per_run_2"] / out["worker_s_per_run_1"]
    out["study_scaling_bound"] = 2.0 / out["per_run_slowdown_2"]
    out["load_average_start"] = load_start
    return out


# -- (e) the study engine --------------------------------------------------------------------------
def measure_studies(ctx: Context) -> None:
    quick = ctx.args.quick
    st = measure(
        ROOT / "scenarios/closure/fit5/case-1.1.toml",
        runs=4 if quick else 8,
        rounds=1 if quick else 2,
        end=2.0 if quick else None,
    )
    ctx.res["studies"] = st
    for key in ("study_runs_per_s_1", "study_runs_per_s_2", "study_overhead", "study_scaling"):
        ctx.res[key] = st[key]


def rows_studies(res: dict[str, Any]) -> list[Row]:
    st = res.get("studies")
    if not st:
        return []
    rows: list[Row] = [
        (f"(e) study engine, {st['runs']} runs of case-1.1", "runs/s", "per run [s]"),
        (
            "  bare hydrocosim.run, one process",
            fmt(st["bare_runs_per_s"]),
            fmt(st["bare_s_per_run"]),
        ),
    ]
    for n in (1, 2):
        r = st[f"study_runs_per_s_{n}"]
        rows.append((f"  Sweep on {n} worker{'s' if n > 1 else ''}", fmt(r), fmt(1 / r)))
    rows.append(("  scaling 2 / 1 workers", fmt(st["study_scaling"]), ""))
    rows.append(
        (
            "  one run on a worker, 1 / 2 workers busy [s]",
            fmt(st["worker_s_per_run_1"]),
            fmt(st["worker_s_per_run_2"]),
        )
    )
    rows.append(("  scaling the CPU allowed (2 / slowdown)", fmt(st["study_scaling_bound"]), ""))
    rows.append(("  engine overhead per run (1 worker vs bare)", fmt(st["study_overhead"]), ""))
    return rows


SECTION = Section(
    "studies",
    "(e) study engine: 1 and 2 workers against bare runs",
    measure_studies,
    rows_studies,
    (
        Target("study scaling >= 1.8x on 2 workers", "study_scaling", lambda v: v >= 1.8),
        Target("study engine overhead <= 5 % per run", "study_overhead", lambda v: v <= 0.05),
    ),
)
