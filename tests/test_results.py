"""Results files: CSV and Parquet round trips with metadata, atomic writes."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pandas as pd
import pytest
from orchestrator_mocks import MOCK_PATHS, mock_factory

from hydrocosim import results
from hydrocosim.unit.runner import run_scenario


def sample_frame() -> pd.DataFrame:
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 1.0, 0.01)
    return pd.DataFrame(
        {
            "time": t,
            "Shafting.speed": 1.0 + rng.normal(size=t.size) * 1e-3,
            "Shafting.x1": rng.normal(size=t.size) * 1e-4,
            "PenstockTurbine.head": np.full(t.size, 1.0 / 3.0),
        }
    )


META = {
    "scenario": {"scenario": {"case": "1.1"}},
    "versions": {"hydrocosim": "0.1.0"},
    "units": {"time": "s", "Shafting.x1": "m"},
    "complete": False,
    "error": "x",
}


def test_parquet_round_trip_is_exact_with_metadata(tmp_path):
    frame = sample_frame()
    path = results.write_parquet(tmp_path / "r.parquet", frame, META)
    back, meta = results.read_parquet(path)
    pd.testing.assert_frame_equal(back, frame, check_exact=True)
    assert meta == META


def test_csv_round_trip_is_exact_with_metadata(tmp_path):
    """A plain CSV, the header line first, the metadata in the JSON beside it."""
    frame = sample_frame()
    path = results.write_csv(tmp_path / "r.csv", frame, META)
    assert path.read_text().startswith("time,Shafting.speed,")
    plain = pd.read_csv(path)  # any CSV reader, no options
    assert plain.columns[0] == "time" and list(plain.columns) == list(frame.columns)
    assert json.loads((tmp_path / "r.json").read_text()) == META
    back, meta = results.read_csv(path)
    pd.testing.assert_frame_equal(back, frame, check_exact=True)
    assert meta == META


def test_csv_of_an_earlier_version_still_reads(tmp_path):
    frame = sample_frame()
    path = tmp_path / "old.csv"
    with path.open("w", newline="") as fh:
        fh.write("# hydrocosim: " + json.dumps(META, sort_keys=True) + "\n")
        frame.to_csv(fh, index=False)
    back, meta = results.read_csv(path)
    pd.testing.assert_frame_equal(back, frame, check_exact=True)
    assert meta == META


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_files_honour_the_umask(tmp_path, umask):
    """Result files get the mode the umask gives, not the 0600 of a temporary."""
    old = os.umask(umask)
    try:
        out = run_scenario(
            write_scenario(tmp_path),
            {},
            tmp_path / "out",
            fmu_paths=MOCK_PATHS,
            factory=mock_factory(),
            plots=True,
        )
    finally:
        os.umask(old)
    assert out.result.complete
    files = sorted((tmp_path / "out").iterdir())
    assert {p.name for p in files} >= {
        "results.csv",
        "results.json",
        "results.parquet",
        "summary.json",
        "timeseries.png",
    }
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask, p.name
    assert stat.S_IMODE((tmp_path / "out").stat().st_mode) == 0o777 & ~umask


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "out" / "x.json"
    results.write_json(target, {"a": 1})

    def broken(p):
        p.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        results.atomic_write(target, broken)
    assert json.loads(target.read_text()) == {"a": 1}  # the old file is intact
    assert [p.name for p in target.parent.iterdir()] == ["x.json"]  # no temp file left


def test_json_refuses_nan(tmp_path):
    with pytest.raises(ValueError):
        results.write_json(tmp_path / "x.json", {"a": float("nan")})


def test_package_versions():
    v = results.package_versions()
    assert {"python", "hydrocosim", "fmpy", "numpy", "pandas"} <= set(v)


SCENARIO = """
[scenario]
case = "load-5"
formulation = "deviation"
parameter_set = "table1"
end_time = 0.5
[load]
changes = [{ time = 0.2, value = -0.05 }]
"""


def write_scenario(folder):
    sc = folder / "s.toml"
    sc.write_text(SCENARIO)
    return sc


def test_run_writes_results_that_round_trip(tmp_path):
    sc = write_scenario(tmp_path)
    out = run_scenario(sc, {}, tmp_path / "out", fmu_paths=MOCK_PATHS, factory=mock_factory())
    assert out.result.complete
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {
        "results.csv",
        "results.json",
        "results.parquet",
        "summary.json",
        "timeseries.png",
        "displacements.png",
    } <= names
    pq_frame, pq_meta = results.read_parquet(out.files["parquet"])
    csv_frame, csv_meta = results.read_csv(out.files["csv"])
    pd.testing.assert_frame_equal(pq_frame, out.result.frame, check_exact=True)
    pd.testing.assert_frame_equal(csv_frame, out.result.frame, check_exact=True)
    assert pq_meta == csv_meta == json.loads(out.files["json"].read_text())
    assert pd.read_csv(out.files["csv"]).columns[0] == "time"
    assert pq_meta["scenario"]["scenario"]["case"] == "load-5"
    assert pq_meta["units"]["Shafting.speed"] == "pu" and pq_meta["units"]["time"] == "s"
    assert pq_meta["complete"] is True and "numpy" in pq_meta["versions"]
    assert list(pq_frame.columns[:2]) == ["time", "PenstockTurbine.torque"]
    summary = json.loads(out.files["summary"].read_text())
    assert summary["case"] == "load-5" and summary["complete"] is True


def test_failed_run_writes_partial_results_marked_incomplete(tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(SCENARIO)
    out = run_scenario(
        sc,
        {},
        tmp_path / "out",
        fmu_paths=MOCK_PATHS,
        factory=mock_factory({"Shafting": {"fail_at": 0.3}}),
        plots=False,
    )
    frame, meta = results.read_parquet(out.files["parquet"])
    assert frame["time"].iloc[-1] == pytest.approx(0.3)
    assert meta["complete"] is False and "Shafting" in meta["error"]
    summary = json.loads(out.files["summary"].read_text())
    assert summary["complete"] is False and "t = 0.3 s" in summary["error"]
