"""The benchmark script runs, writes its JSON keys, and reports libcosim as
unavailable, with the reason, where libcosimpy cannot run (the figures are not tested here:
they are the benchmark's output, benchmarks/README.md)."""

from __future__ import annotations

import json
import math
import stat
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import overhead  # noqa: E402
import run  # noqa: E402

KEYS = (
    "overhead_us_per_fmu_step",
    "libcosim_ratio",
    "loadstep_vs_monolithic_ratio",
    "suite_wall_s",
    "peak_memory_mb",
    "study_runs_per_s_1",
    "study_runs_per_s_2",
    "study_overhead",
)


def test_libcosim_that_cannot_be_imported_is_reported_with_the_reason(tmp_path):
    fake = tmp_path / "python"
    fake.write_text(
        "#!/bin/sh\necho \"ModuleNotFoundError: No module named 'libcosimpy'\" >&2\nexit 1\n"
    )
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    value, reason, runs = overhead.libcosim_us(tmp_path / "x.fmu", 3, 10, python=str(fake))
    assert value is None and runs == {}
    assert reason == "libcosimpy failed (ModuleNotFoundError: No module named 'libcosimpy')"


@pytest.mark.slow
@pytest.mark.extra("studies")  # section (e) runs a study on Dask
def test_quick_benchmark_writes_every_key(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert run.main(["--quick", "--no-loadstep", "--no-libcosim", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert all(k in data for k in KEYS)
    assert data["libcosim_ratio"] is None and data["libcosim_available"] is False
    assert data["libcosim_reason"] == "not measured (--no-libcosim)"
    # a difference of two timings: its sign in a --quick run on a noisy machine is not a result
    overhead = data["overhead_us_per_fmu_step"]
    assert overhead is None or (isinstance(overhead, float) and math.isfinite(overhead))
    assert data["machine"]["cores"] >= 1 and "fmpy" in data["machine"]["packages"]
    assert "our master overhead" in capsys.readouterr().out
