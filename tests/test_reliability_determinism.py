"""Reproducibility: identical inputs give bit-identical results, in one process and in
two (each with its own hash seed)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
from reliability_support import CLOSURE, write

from hydrocosim import results
from hydrocosim.unit.runner import run_scenario

SCENARIO = CLOSURE.replace("end_time = 0.1", "end_time = 0.3").replace(
    "step = 0.01", 'step = 0.01\nscheme = "gauss-seidel"\nextrapolation = "linear"'
)
FILES = ("results.csv", "results.parquet", "summary.json")


def _run(fmus: dict[str, Path], path: Path, out: Path) -> pd.DataFrame:
    run = run_scenario(path, out_dir=out, plots=False, fmu_paths=fmus)
    assert run.result.complete, run.result.message
    return run.result.frame


def _assert_identical(a: Path, b: Path) -> None:
    for name in FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    fa, ma = results.read_parquet(a / "results.parquet")
    fb, mb = results.read_parquet(b / "results.parquet")
    assert fa.to_numpy().tobytes() == fb.to_numpy().tobytes() and ma == mb


def test_same_scenario_twice_in_one_process_is_bit_identical(built_fmus, tmp_path):
    path = write(tmp_path, SCENARIO)
    first = _run(built_fmus, path, tmp_path / "a")
    second = _run(built_fmus, path, tmp_path / "b")
    assert first.to_numpy().tobytes() == second.to_numpy().tobytes()
    pd.testing.assert_frame_equal(first, second, check_exact=True)
    _assert_identical(tmp_path / "a", tmp_path / "b")
    # the data on disk are the computed numbers, exactly
    csv, _ = results.read_csv(tmp_path / "a" / "results.csv")
    assert csv.to_numpy().tobytes() == first.to_numpy().tobytes()
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["complete"] is True
    # what makes the bytes comparable: nothing in them depends on when or where they ran
    for name in FILES:
        text = (tmp_path / "a" / name).read_bytes().decode("latin-1")
        assert str(tmp_path / "a") not in text  # the output folder is not recorded
        for marker in ("generationDateAndTime", "created_at", "timestamp", os.uname().nodename):
            assert marker not in text, (name, marker)


def test_same_scenario_in_another_process_is_bit_identical(built_fmus, tmp_path):
    path = write(tmp_path, SCENARIO)
    _run(built_fmus, path, tmp_path / "here")
    fmus = json.dumps({b: str(p) for b, p in built_fmus.items()})  # the same FMUs
    env = {**os.environ, "PYTHONHASHSEED": "12345", "MPLBACKEND": "Agg"}
    code = (
        "import json, sys; from pathlib import Path; "
        "from hydrocosim.unit.runner import run_scenario; "
        "r = run_scenario(Path(sys.argv[1]), out_dir=Path(sys.argv[2]), plots=False, "
        "fmu_paths={b: Path(p) for b, p in json.loads(sys.argv[3]).items()}); "
        "sys.exit(0 if r.result.complete else 1)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(path), str(tmp_path / "there"), fmus],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    _assert_identical(tmp_path / "here", tmp_path / "there")
