"""The study engine on a real ``dask.distributed`` cluster: a ``dask scheduler`` and two
``dask worker`` processes started on 127.0.0.1 by the tests (tests/dask_support.py)."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from dask_support import running_cluster, study_cli, wait_for_files

import hydrocosim
from hydrocosim.cli import main
from hydrocosim.studies import read_study
from hydrocosim.unit.summary import RECORD_KEYS

pytestmark = pytest.mark.extra("studies")
ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "scenarios" / "closure" / "fit5" / "case-1.1.toml"
T_W = [1.8, 2.0, 2.2]
OPENINGS = [0.55, 0.6, 0.65, 0.7]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory):
    """A scheduler and two workers for the module's tests, stopped afterwards."""
    with running_cluster(tmp_path_factory.mktemp("dask"), 2) as c:
        yield c


def serial_record(end: float, **inputs: float) -> dict:
    """The same run done the ordinary way: ``hydrocosim.run`` in this process."""
    law = [[0.0, 1.0], [4.0, inputs.pop("opening")], [20.0, 0.0]]
    out = hydrocosim.run(CASE, end_time=end, overrides={"governor.law": law}, **inputs)
    return {**out.record, **{k: out.summary.get(k) for k in ("speed_rise", "head_rise")}}


def test_twelve_run_sweep_through_scheduler_equals_serial_runs(cluster, tmp_path, capsys):
    out = tmp_path / "sweep"
    code = main(
        [
            "sweep", str(CASE),
            "--vary", "T_w=1.8:2.2:3",
            "--vary", "law.1.opening=" + ",".join(map(str, OPENINGS)),
            "--end", "1.0",
            "--scheduler", cluster.address,
            "--out", str(out),
            "--no-progress",
        ]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    frame = read_study(out)
    assert len(frame) == 12 and frame["run_id"].is_unique
    assert (frame["status"] == "complete").all()
    assert frame["worker"].nunique() == 2, "both workers ran runs"
    assert list(zip(frame["T_w"], frame["law.1.opening"], strict=True)) == [
        (w, y) for w in T_W for y in OPENINGS
    ]
    consolidated = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(consolidated, frame)
    # bit-for-bit the runs done one by one, fresh FMUs each time, in this process
    for _, row in frame.iterrows():
        ref = serial_record(1.0, T_w=row["T_w"], opening=row["law.1.opening"])
        for key in [k for k in RECORD_KEYS if k != "complete"] + ["speed_rise", "head_rise"]:
            assert row[key] == ref[key] or (pd.isna(row[key]) and ref[key] is None), key
    err = capsys.readouterr().err
    assert "dashboard: not available (the scheduler runs without a dashboard)" in err


def test_worker_killed_mid_study_completes_without_duplicate_or_missing_rows(tmp_path):
    """Dask reschedules the killed worker's run on the other worker; every run is stored
    once."""
    with running_cluster(tmp_path / "dask", 2) as cluster:
        out = tmp_path / "sweep"
        proc = study_cli(
            "sweep", str(CASE),
            "--vary", "T_w=1.6:2.4:10",
            "--end", "4.0",
            "--scheduler", cluster.address,
            "--out", str(out),
            "--no-progress", "--no-plots",
            log=tmp_path / "cli.log",
        )  # fmt: skip
        try:
            n = wait_for_files(out / "runs", 2, proc, timeout=120)
            assert n < 10, "the study ended before a worker could be killed"
            cluster.kill_worker(0)
            code = proc.wait(timeout=240)
        finally:
            if proc.poll() is None:
                proc.kill()
        log = (tmp_path / "cli.log").read_text()
        assert code == 0, log
    frame = read_study(out)
    assert len(frame) == 10 and frame["run_id"].is_unique
    assert sorted(frame["index"]) == list(range(10))
    assert (frame["status"] == "complete").all(), frame[["status", "error"]]
    assert len(list((out / "runs").glob("*.parquet"))) == 10


def test_resume_after_interrupt_runs_only_the_missing_rows(cluster, tmp_path, capsys):
    out = tmp_path / "sweep"
    args = [
        "sweep", str(CASE),
        "--vary", "T_w=1.6:2.4:9",
        "--end", "3.0",
        "--scheduler", cluster.address,
        "--out", str(out),
        "--no-progress", "--no-plots",
    ]  # fmt: skip
    proc = study_cli(*args, log=tmp_path / "cli.log")
    try:
        wait_for_files(out / "runs", 3, proc, timeout=120)
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    log = (tmp_path / "cli.log").read_text()
    assert code == 1 and "interrupted" in log, log
    before = read_study(out)
    k = len(before)
    assert 3 <= k < 9, f"{k} runs stored before the interrupt"
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.parquet")}
    # a new study in the same folder is refused, --resume continues it
    assert main(args) == 2
    assert "pass --resume" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0
    err = capsys.readouterr().err
    assert f"{k} of 9 runs already stored, {9 - k} to run" in err
    after = read_study(out)
    assert len(after) == 9 and after["run_id"].is_unique
    assert sorted(after["index"]) == list(range(9))
    assert (after["status"] == "complete").all()
    kept = after[after["run_id"].isin(before["run_id"])]
    pd.testing.assert_frame_equal(kept.reset_index(drop=True), before.reset_index(drop=True))
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.parquet")
            if p.name in stamps} == stamps  # fmt: skip
    assert after["session"].nunique() == 2
    assert (after["session"] != before["session"].iloc[0]).sum() == 9 - k


def test_unreachable_scheduler_is_bad_input(tmp_path, capsys):
    code = main(
        ["sweep", str(CASE), "--vary", "T_w=1.8:2.2:2", "--scheduler", "tcp://127.0.0.1:9",
         "--timeout", "1", "--out", str(tmp_path / "s")]
    )  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--scheduler: cannot reach the scheduler tcp://127.0.0.1:9 within 1 s" in err
    assert not (tmp_path / "s").exists()


def test_no_process_left(cluster):
    """The module cluster's processes are the only study processes of this environment: the
    CLI runs and the cluster the worker-kill test started left nothing behind."""
    venv = str(Path(sys.executable).parent)
    ps = subprocess.run(["ps", "-wweo", "pid,pgid,args"], capture_output=True, text=True).stdout
    leaders = {str(p.pid) for p in cluster.procs}
    ours = [
        line.split(None, 2)
        for line in ps.splitlines()[1:]
        if venv in line
        and ("hydrocosim.cli" in line or " worker " in line or " scheduler " in line)
    ]
    assert ours, "the module cluster's processes should be listed"
    stray = [" ".join(f) for f in ours if f[1] not in leaders]
    assert not stray, stray
