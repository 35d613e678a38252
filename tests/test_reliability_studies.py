"""Studies that never mix or lose results: worker threads with FMUs of their own, failures of
the environment run again on resume, study folders locked and never mixed with other files,
unknown metrics refused before anything starts, unreadable run files named and run again, a
cluster that is gone ending the study in one line, and ``--jobs`` within what can be used.

The clusters are on 127.0.0.1 only: a thread cluster inside the test process (no worker
process to start), or ``dask`` processes (tests/dask_support.py), each stopped by its test."""

from __future__ import annotations

import time

import pandas as pd
import pytest
from dask_support import running_cluster, study_cli, wait_for_files
from test_studies_cluster import CASE

import hydrocosim
from hydrocosim.cli import main
from hydrocosim.errors import ScenarioError
from hydrocosim.results import lock_folder
from hydrocosim.studies import Sweep, execute, read_study
from hydrocosim.studies.dataset import RunStore
from hydrocosim.studies.engine import local_workers
from hydrocosim.studies.study import load_base, make_tasks, metric_list

pytestmark = pytest.mark.extra("studies")  # Dask clusters and studies

SHORT = {"scenario.end_time": 0.5}


@pytest.fixture(scope="module")
def threads():
    """A cluster of one worker with two threads in this process (no process to start)."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(  # in-process: its scheduler and worker talk inproc://, no socket
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        Client(cluster, set_as_default=False) as client,
    ):  # fmt: skip
        yield client


def sweep(**vary) -> Sweep:
    return Sweep(CASE, vary or {"T_w": (1.8, 2.2, 3)}, overrides=SHORT)


# -- threads ------------------------------------------------------------------------------------
def test_a_worker_with_two_threads_runs_every_run_as_a_fresh_run(threads, tmp_path):
    """Two runs at once in one worker process: each thread has FMUs of its own (it was 5 of 6
    runs ``failed``: "an instance of this FMU is still alive in this process")."""
    frame = sweep(T_w=(1.8, 2.3, 6)).run(threads, out=tmp_path / "s", progress=False)
    assert (frame["status"] == "complete").all(), frame[["status", "error"]]
    ref = hydrocosim.run(CASE, overrides=SHORT, T_w=2.3).record
    assert frame.iloc[-1]["speed_max"] == ref["speed_max"]
    assert frame.iloc[-1]["head_max"] == ref["head_max"]


@pytest.mark.slow
def test_a_dask_worker_with_two_threads_on_an_existing_cluster(tmp_path):
    with running_cluster(tmp_path / "dask", 1, nthreads=2) as cluster:
        frame = sweep(T_w=(1.8, 2.3, 6)).run(cluster.address, progress=False)
    assert (frame["status"] == "complete").all(), frame[["status", "error"]]
    assert frame["worker"].nunique() == 1


# -- failures of the environment ------------------------------------------------------------
def test_a_failure_of_the_environment_is_run_again_on_resume(threads, tmp_path, monkeypatch):
    base, _ = load_base(CASE, SHORT)
    task = make_tasks(base, [{"T_w": 2.0}], metric_list(None))[0]
    import hydrocosim.cosim.fmu_cache as sims

    def broken():
        raise OSError(28, "No space left on device")

    with monkeypatch.context() as m:
        m.setattr(sims, "process_fmu_cache", broken)
        row = execute(task)
    assert row["status"] == "failed" and row["retry"] is True, row["error"]
    assert "No space left on device" in row["error"]
    bad = make_tasks(base, [{"c_s": 1e-4}], metric_list(None), strict=False)[0]
    assert execute(bad)["retry"] is False  # the input's fault: the same every time

    out = tmp_path / "s"
    study = sweep()
    first = study.run(threads, out=out, progress=False)
    store = study.store(out)
    env, wrong = first.iloc[0].to_dict(), first.iloc[1].to_dict()
    store.write({**env, "status": "failed", "error": "OSError: disk full", "retry": True})
    store.write({**wrong, "status": "failed", "error": "bad input", "retry": False})
    lines: list[str] = []
    again = sweep().run(threads, out=out, progress=False, resume=True, echo=lines.append)
    assert "2 of 3 runs already stored, 1 to run (1 stored as lost or failed by their " \
        "environment)" in lines  # fmt: skip
    assert list(again["status"]) == ["complete", "failed", "complete"]
    assert again.iloc[0]["speed_max"] == first.iloc[0]["speed_max"]


# -- study folders --------------------------------------------------------------------------
def test_a_study_never_goes_into_a_folder_of_other_results(tmp_path, capsys):
    """A run's result set, or a user's own ``results.csv``: refused, untouched, before any
    cluster starts."""
    run_out = tmp_path / "run"
    hydrocosim.run(CASE, out=run_out, overrides=SHORT, plots=False)
    user = tmp_path / "mine"
    user.mkdir()
    (user / "results.csv").write_text("a,b\n1,2\n")
    for folder in (run_out, user):
        before = {p.name: p.read_bytes() for p in folder.iterdir()}
        args = ["sweep", str(CASE), "--vary", "T_w=1.8:2.2:2", "--out", str(folder)]
        assert main([*args, "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert f"{folder}: --out: holds files that are not a study's (" in err, err
        assert "cluster:" not in err and err.count("\n") == 2  # the plan line, the error
        assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_a_second_study_into_one_folder_is_refused_while_the_first_runs(tmp_path, capsys):
    out = tmp_path / "s"
    lock = lock_folder(out)  # held as the first study holds it
    try:
        args = ["sweep", str(CASE), "--vary", "T_w=1.8:2.2:2", "--out", str(out)]
        assert main([*args, "--no-progress"]) == 2
    finally:
        lock.release()
    err = capsys.readouterr().err
    assert f"{out}: --out: is being written by another hydrocosim run (process " in err
    assert not out.exists()


def test_a_run_file_of_another_study_is_named_and_left_out(threads, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    sweep().run(threads, out=a, progress=False)
    sweep(K_h=[1e5]).run(threads, out=b, progress=False)
    stray = next((b / "runs").glob("*.parquet"))
    (a / "runs" / stray.name).write_bytes(stray.read_bytes())
    lines: list[str] = []
    frame = sweep().run(threads, out=a, progress=False, resume=True, echo=lines.append)
    assert f"{a / 'runs' / stray.name}: a run of another study; left out of this study's " \
        "results" in lines  # fmt: skip
    assert len(frame) == 3 and sorted(frame["index"]) == [0, 1, 2]
    assert len(pd.read_parquet(a / "results.parquet")) == 3
    assert len(read_study(a)) == 3


def test_unreadable_run_files_are_named_removed_and_run_again(threads, tmp_path):
    out = tmp_path / "s"
    first = sweep().run(threads, out=out, progress=False)
    runs = sorted((out / "runs").glob("*.parquet"))
    runs[0].write_bytes(b"PAR1 not really")
    runs[1].write_bytes(b"")
    lines: list[str] = []
    again = sweep().run(threads, out=out, progress=False, resume=True, echo=lines.append)
    named = [line for line in lines if "cannot be read" in line]
    assert len(named) == 2 and all("removed, its run is done again" in x for x in named)
    assert {runs[0].name, runs[1].name} == {line.split(": ")[0].split("/")[-1] for line in named}
    assert (again["status"] == "complete").all() and len(again) == 3
    pd.testing.assert_series_equal(again["speed_max"], first["speed_max"])


# -- metrics --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "args, field",
    [
        (["optimize", str(CASE), "--objectives", "speed_rize,head_rise"], "--objectives"),
        (["optimize", str(CASE), "--objectives", "case"], "--objectives"),
        (["optimize", str(CASE), "--constraint", "head_rize<=0.3"], "--constraint"),
        (["sweep", str(CASE), "--vary", "T_w=1.8:2.2:2", "--metric", "speed_rize"], "--metric"),
        (["calibrate", str(CASE), "--fit", "T_w", "--target", "speed_rize=0.4"], "--target"),
    ],
)
def test_an_unknown_metric_is_refused_before_anything_runs(args, field, tmp_path, capsys):
    t0 = time.monotonic()
    assert main([*args, "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"command line: {field}: expected a " in err, err
    if "rize" in " ".join(args):
        assert "(did you mean " in err
    assert "cluster:" not in err and not (tmp_path / "o").exists()
    assert time.monotonic() - t0 < 15


# -- a cluster that is gone -----------------------------------------------------------------
@pytest.mark.parametrize("gone", ["workers", "scheduler"])
def test_a_study_whose_cluster_is_gone_ends_in_one_line(gone, tmp_path):
    """The only worker, or the scheduler, killed mid-study: the study stops within
    --worker-timeout (3 s here) and a few seconds of teardown, with one line on stderr and
    no Dask traceback; the runs stored are kept for --resume."""
    with running_cluster(tmp_path / "dask", 1) as cluster:
        out = tmp_path / "s"
        proc = study_cli(
            "sweep", str(CASE), "--vary", "T_w=1.6:2.4:8", "--end", "3.0",
            "--scheduler", cluster.address, "--worker-timeout", "3",
            "--out", str(out), "--no-progress", "--no-plots",
            log=tmp_path / "cli.log",
        )  # fmt: skip
        try:
            wait_for_files(out / "runs", 1, proc, timeout=120)
            if gone == "workers":
                cluster.kill_worker(0)
            else:
                cluster.kill_scheduler()
            t0 = time.monotonic()
            code = proc.wait(timeout=60)
            took = time.monotonic() - t0
        finally:
            if proc.poll() is None:
                proc.kill()
    log = (tmp_path / "cli.log").read_text()
    assert code == 1, log
    assert took < 3 + 15, f"{took:.1f} s after the kill"
    lines = [line for line in log.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("hydrocosim: error:")]
    expected = (
        "no worker is connected to the scheduler tcp://127.0.0.1:"
        if gone == "workers"
        else "the connection to the scheduler tcp://127.0.0.1:"
    )
    assert len(errors) == 1 and expected in errors[0], log
    assert gone != "workers" or "for 3 s (--worker-timeout)" in errors[0]
    assert "stored; start the cluster" in errors[0] and "--resume" in errors[0]
    assert "Traceback" not in log and "distributed." not in log, log
    assert len(read_study(out)) >= 1


# -- --jobs ---------------------------------------------------------------------------------
def test_jobs_are_bounded_by_the_machine_and_the_study(tmp_path, capsys):
    n, why = local_workers(64, 2)
    assert n <= 2 and why is not None and why.startswith("--jobs 64: ")
    assert local_workers(1, 10) == (1, None)
    assert local_workers(None, 1)[0] == 1
    for bad in (0, -1):
        with pytest.raises(ScenarioError, match="--jobs: expected a whole number N >= 1"):
            local_workers(bad)
    args = ["sweep", str(CASE), "--vary", "T_w=1.8:2.2:2", "--jobs", "0"]
    assert main([*args, "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "command line: --jobs: expected a whole number N >= 1 of workers, got 0" in err
    assert "cluster:" not in err and not (tmp_path / "o").exists()


def test_a_store_holds_rows_of_its_own_study_only(tmp_path):
    cols = [("run_id", "string"), ("index", "int64"), ("status", "string"), ("study", "string")]
    mine = RunStore(tmp_path, {"kind": "sweep", "base_digest": "a", "identity": 1}, cols)
    other = RunStore(tmp_path, {"kind": "sweep", "base_digest": "a", "identity": 2}, cols)
    mine.open(resume=False)
    mine.write({"run_id": "r1", "index": 0, "status": "complete"})
    other.write({"run_id": "r2", "index": 0, "status": "complete"})
    assert list(mine.rows()["run_id"]) == ["r1"] and list(other.rows()["run_id"]) == ["r2"]
