"""A fitted runner in a run: ``hydrocosim turbine fit`` on the table of a runner other than the
paper's, then ``hydrocosim run --parameter-set`` with the file it wrote, with the native and
the pythonfmu FMUs: the two kinds agree (to 1e-9, as for the paper's runner), and the transient
is that runner's, not the paper's."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from native_support import OTHER_RUNNER

from hydrocosim import cli
from hydrocosim.errors import EXIT_OK
from hydrocosim.fmus.physics.parameters import read_parameter_set_file
from hydrocosim.fmus.physics.turbine import SurfaceCluster, characteristic_table

CLOSURE = """[scenario]
case = "1.3"
formulation = "per-unit"
parameter_set = "fit5"
end_time = 3.0

[coupling]
step = 0.01

[governor]
mode = "law"
law = [[0.0, 1.0], [4.0, 0.5], [20.0, 0.0]]
"""


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """The other runner's characteristic, fitted on the command line (auto:3, base fit5)."""
    folder = tmp_path_factory.mktemp("fitted")
    table = characteristic_table(
        OTHER_RUNNER, np.round(np.linspace(0.05, 1.0, 20), 12), np.linspace(0.6, 1.6, 6), (0.8, 1.2)
    )
    table.to_csv(folder / "runner-b.csv", index=False)
    out = folder / "runner-b.toml"
    args = ["turbine", "fit", str(folder / "runner-b.csv"), "-o", str(out), "--base", "fit5"]
    assert cli.main([*args, "--no-plots"]) == EXIT_OK
    return out


def test_the_fit_is_the_other_runner(fitted):
    file = read_parameter_set_file(fitted)
    runner = SurfaceCluster.from_mapping(file.values)
    for name, value in OTHER_RUNNER.as_dict().items():
        assert getattr(runner, name) == pytest.approx(value, rel=1e-6), name


def _run(tmp_path, monkeypatch, kind: str, parameter_set: str) -> tuple[pd.DataFrame, dict]:
    monkeypatch.chdir(tmp_path)
    scenario = tmp_path / "case-1.3.toml"
    scenario.write_text(CLOSURE)
    json_file = tmp_path / f"{kind}-{parameter_set.replace('/', '_')}.json"
    args = ["run", "case-1.3.toml", "--parameter-set", parameter_set, "--fmus", kind]
    code = cli.main([*args, "--no-plots", "--no-progress", "--json", str(json_file), "--force"])
    assert code == EXIT_OK
    [record] = json.loads(json_file.read_text())
    folder = tmp_path / "results" / "case-1.3"  # the scenario's folder, whatever the set
    return pd.read_csv(folder / "results.csv", comment="#"), record


def test_a_fitted_runner_runs_alike_in_both_fmu_kinds(fitted, tmp_path, monkeypatch):
    (tmp_path / "runners").mkdir()
    (tmp_path / "runners" / "runner-b.toml").write_text(fitted.read_text())
    native, record = _run(tmp_path, monkeypatch, "native", "runners/runner-b.toml")
    python, python_record = _run(tmp_path, monkeypatch, "pythonfmu", "runners/runner-b.toml")
    assert record["parameter_set"] == str(tmp_path / "runners" / "runner-b.toml")
    assert list(native.columns) == list(python.columns) and len(native) == len(python) == 301
    for column in native.columns:
        scale = max(float(np.abs(python[column]).max()), 1e-300)
        assert np.abs(native[column] - python[column]).max() <= 1e-9 * scale, column
    assert record["speed_max"] == pytest.approx(python_record["speed_max"], rel=1e-9)
    paper, _ = _run(tmp_path, monkeypatch, "native", "fit5")
    assert abs(paper["Shafting.speed"].max() - native["Shafting.speed"].max()) > 1e-2
