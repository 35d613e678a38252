"""The study engine without a cluster: FMU reuse, study inputs, the run store, rows of failed
runs, and the command line's bad input; then the Python API on a small local cluster."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from test_studies_cluster import CASE, ROOT

import hydrocosim
from hydrocosim.cli import main
from hydrocosim.cosim.simulators import CachedFMUSimulator, FMUCache
from hydrocosim.errors import ModelError, ScenarioError
from hydrocosim.studies import Calibrate, Optimize, Sweep, execute, read_study
from hydrocosim.studies.dataset import RunStore
from hydrocosim.studies.inputs import (
    apply_inputs,
    grid_design,
    lhs_design,
    parse_vary,
    run_id,
    scenario_digest,
)
from hydrocosim.studies.metrics import default_metrics
from hydrocosim.studies.optimize import LAWS, guarantee_constraints, parse_constraint
from hydrocosim.studies.study import load_base, make_tasks, metric_list
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.scenario import load_scenario
from hydrocosim.unit.summary import RECORD_KEYS

pytestmark = pytest.mark.extra("studies")
SHORT = {"scenario.end_time": 1.0}


# -- FMU reuse -------------------------------------------------------------------------------
def test_reused_fmus_give_bit_identical_results_to_fresh_runs():
    cache = FMUCache()
    values = [1.8, 2.2, 1.8]
    fresh = [hydrocosim.run(CASE, overrides=SHORT, T_w=w).frame for w in values]
    reused = [
        run_scenario(CASE, {**SHORT, "parameters.T_w": w}, write=False, factory=cache).frame
        for w in values
    ]
    assert cache.loads == 3 and cache.reuses == 6 and len(cache) == 3
    for a, b in zip(fresh, reused, strict=True):
        pd.testing.assert_frame_equal(a, b, check_exact=True)
        assert a.to_numpy().tobytes() == b.to_numpy().tobytes()
    assert not fresh[0].equals(fresh[1])  # the parameter did change something
    cache.clear()
    assert len(cache) == 0


def test_cache_allows_one_live_instance_per_fmu_and_drops_an_fmu_that_failed(built_fmus):
    cache = FMUCache()
    path = built_fmus["GovernorServo"]
    first = cache("GovernorServo", path)
    assert isinstance(first, CachedFMUSimulator)
    first.bind([], [])
    first.setup(0.0, 1.0, {})
    second = cache("GovernorServo", path)
    with pytest.raises(ModelError, match="still alive"):
        second.setup(0.0, 1.0, {})
    first.close()
    first.close()  # safe twice
    # a run whose Shafting fails fatally at initialisation: its FMU leaves the cache ...
    bad = run_scenario(CASE, {**SHORT, "parameters.c_s": 1e-4}, write=False, factory=cache)
    assert not bad.complete and "c_s" in bad.error
    assert cache.loads >= 3
    # ... and the next run loads it anew and matches a fresh run bit for bit
    good = run_scenario(CASE, SHORT, write=False, factory=cache).frame
    pd.testing.assert_frame_equal(good, hydrocosim.run(CASE, overrides=SHORT).frame)
    cache.clear()


# -- inputs ----------------------------------------------------------------------------------
def test_vary_grammar_and_designs():
    r = parse_vary("T_w=1.5:2.5:3")
    assert r.grid() == [1.5, 2.0, 2.5]
    assert parse_vary("step=0.01,0.02").name == "coupling.step"
    assert parse_vary("law.1.opening=0.5,0.6").grid() == [0.5, 0.6]
    grid = grid_design([r, parse_vary("law.1.opening=0.5,0.6")])
    assert len(grid) == 6 and grid[1] == {"T_w": 1.5, "law.1.opening": 0.6}
    ranges = [parse_vary("T_w=1:3", sampling=True), parse_vary("K_h=1e5:2e5", sampling=True)]
    a, b = lhs_design(ranges, 8, seed=4), lhs_design(ranges, 8, seed=4)
    assert a == b and a != lhs_design(ranges, 8, seed=5)
    t_w = sorted(p["T_w"] for p in a)
    assert all(1 <= v <= 3 for v in t_w)
    # Latin hypercube: one point in each of the 8 strata of each range
    assert sorted(int((v - 1) / 2 * 8) for v in t_w) == list(range(8))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("T_w", "expected NAME=START:STOP:N"),
        ("T_x=1:2:3", "--vary T_x: expected a model parameter"),
        ("T_w=1:2", "expected START:STOP:N"),
        ("T_w=1:2:0", "expected a whole number N >= 1"),
        ("T_w=a:2:3", "expected numbers"),
        ("T_w=1:inf:3", "expected finite numbers"),
    ],
)
def test_bad_vary_is_one_line_exit_2(text, message, capsys, tmp_path):
    assert main(["sweep", str(CASE), "--vary", text, "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and err[0].startswith("hydrocosim: error:")
    assert not (tmp_path / "s").exists()


def test_invalid_design_point_is_refused_before_anything_runs(capsys, tmp_path):
    code = main(["sweep", str(CASE), "--vary", "step=0.01,0.013", "--out", str(tmp_path / "s")])
    assert code == 2
    err = capsys.readouterr().err
    assert "point 1 (coupling.step=0.013)" in err and "whole number of coupling steps" in err


def test_inputs_apply_to_the_scenario():
    base, _ = load_base(CASE)
    s = apply_inputs(base, {"law.-1.time": 18.0, "law.1.opening": 0.65, "T_w": 1.9})
    assert s.governor.law == [(0.0, 1.0), (4.0, 0.65), (18.0, 0.0)]
    assert s.parameters["T_w"] == 1.9
    load = load_scenario(ROOT / "scenarios" / "load" / "decrease-5.toml")
    s = apply_inputs(load, {"load.change": -0.08, "load.time": 10.0})
    assert s.load.changes[0].value == load.load.initial - 0.08 and s.load.changes[0].time == 10.0
    with pytest.raises(ScenarioError, match=r"law\.5\.time: expected a point index"):
        apply_inputs(base, {"law.5.time": 3.0})
    with pytest.raises(ScenarioError, match=r"load\.change: expected a scenario with a load"):
        apply_inputs(base, {"load.change": 0.1})


def test_run_ids_come_from_the_inputs_and_the_base():
    base, _ = load_base(CASE)
    d = scenario_digest(base)
    assert run_id(d, {"T_w": 2.0, "K_h": 1.0}) == run_id(d, {"K_h": 1.0, "T_w": 2.0})
    assert run_id(d, {"T_w": 2.0}) != run_id(d, {"T_w": math.nextafter(2.0, 3.0)})
    other = scenario_digest(apply_inputs(base, {"T_ab": 7.0}))
    assert run_id(d, {"T_w": 2.0}) != run_id(other, {"T_w": 2.0})
    tasks = make_tasks(base, [{"T_w": 2.0}, {"T_w": 2.0}, {"T_w": 2.1}], metric_list(None))
    assert [t.index for t in tasks] == [0, 2]  # a point twice is one run


# -- rows ------------------------------------------------------------------------------------
def test_a_failing_run_is_a_row_with_its_error():
    base, _ = load_base(CASE)
    base = apply_inputs(base, {"end_time": 1.0})
    metrics = metric_list(["rotor_x_max_mm"])
    ok, bad = make_tasks(base, [{"T_w": 2.0}, {"c_s": 1e-4}], metrics)
    row = execute(ok)
    assert row["status"] == "complete" and row["error"] is None
    assert set(default_metrics()) <= set(row) and row["speed_max"] > 1.0
    assert row["speed_rise_margin"] is None  # not judged: the run ends before T_close
    assert row["worker"].startswith("local:") and row["wall_s"] > 0
    failed = execute(bad)
    assert failed["status"] == "incomplete" and "c_s" in failed["error"]
    gone = make_tasks(base.model_copy(update={"fmus": base.fmus.model_copy(
        update={"Shafting": str(ROOT / "missing.fmu")})}), [{}], metrics)[0]  # fmt: skip
    row = execute(gone)
    assert row["status"] == "failed" and "missing.fmu" in row["error"]


def test_margins_are_limit_minus_rise():
    base, _ = load_base(CASE)
    task = make_tasks(apply_inputs(base, {"step": 0.02}), [{}], metric_list(None))[0]
    row = execute(task)
    assert row["guarantee_pass"] is False  # case 1.1 fails the speed guarantee
    assert row["speed_rise_margin"] == pytest.approx(0.45 - row["speed_rise"], abs=0)
    assert row["head_rise_margin"] == 0.30 - row["head_rise"] > 0
    assert row["speed_rise_margin"] < 0


def test_store_refuses_another_study_and_never_holds_a_run_twice(tmp_path):
    cols = [("run_id", "string"), ("index", "int64"), ("x", "float64"), ("status", "string")]
    store = RunStore(tmp_path, {"kind": "sweep", "base_digest": "a", "identity": 1}, cols)
    assert store.open(resume=False) == 0
    store.write({"run_id": "r1", "index": 0, "x": 1.0, "status": "complete"})
    store.write({"run_id": "r1", "index": 0, "x": 1.0, "status": "complete"})
    store.write({"run_id": "r2", "index": 1, "x": None, "status": "failed"})
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["r1.parquet", "r2.parquet"]
    frame = store.rows()
    assert list(frame["run_id"]) == ["r1", "r2"] and pd.isna(frame["x"].iloc[1])
    with pytest.raises(ScenarioError, match="pass --resume"):
        RunStore(tmp_path, store.manifest, cols).check(resume=False)
    other = RunStore(tmp_path, {**store.manifest, "identity": 2}, cols)
    with pytest.raises(ScenarioError, match="identity: expected the same study"):
        other.check(resume=True)
    assert RunStore(tmp_path, store.manifest, cols).check(resume=True) == 2
    manifest = json.loads((tmp_path / "study.json").read_text())
    assert manifest["kind"] == "sweep"


# -- optimisation pieces ---------------------------------------------------------------------
def test_law_shapes_and_constraints():
    two = LAWS["two-stage"]
    assert two.points([4.0, 0.7, 16.0]) == [(0.0, 1.0), (4.0, 0.7), (20.0, 0.0)]
    assert two.inputs([4.0, 0.7, 16.0]) == {
        "law.1.time": 4.0,
        "law.1.opening": 0.7,
        "law.2.time": 20.0,
    }
    three = LAWS["three-stage"]
    assert three.points([3.0, 0.7, 2.0, 0.8, 15.0])[-2:] == [(5.0, 0.8), (20.0, 0.0)]
    c = parse_constraint("head_rise<=0.3")
    assert (c.key, c.op, c.value) == ("head_rise", "<=", 0.3) and c.violation(0.31) > 0
    assert parse_constraint("speed_rise_margin>=0").violation(0.1) < 0
    with pytest.raises(ScenarioError, match="--constraint"):
        parse_constraint("head_rise<0.3")
    limits = [(g.key, g.value) for g in guarantee_constraints(load_scenario(CASE))]
    assert limits == [("speed_rise", 0.455), ("head_rise", 0.305)]


# -- the Python API on a local cluster -------------------------------------------------------
@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0"
        ) as cluster,
        Client(cluster, set_as_default=False) as c,
    ):
        yield c


def test_sweep_api_with_a_client(client, tmp_path):
    assert (hydrocosim.Sweep, hydrocosim.Optimize, hydrocosim.Calibrate) == (
        Sweep,
        Optimize,
        Calibrate,
    )
    study = Sweep(CASE, vary={"T_w": (1.8, 2.2, 2), "step": [0.01, 0.02]}, overrides=SHORT)
    frame = study.run(client, out=tmp_path / "s", progress=False)
    assert len(frame) == 4 and (frame["status"] == "complete").all()
    assert list(frame.columns[:4]) == ["run_id", "index", "T_w", "coupling.step"]
    assert set(RECORD_KEYS) <= set(frame.columns)
    assert {"heatmap-speed_max", "parquet", "csv"} <= set(study.files)
    pd.testing.assert_frame_equal(read_study(tmp_path / "s"), frame)
    ref = hydrocosim.run(CASE, overrides=SHORT, T_w=2.2, step=0.02).record
    row = frame.iloc[3]
    assert (row["T_w"], row["coupling.step"]) == (2.2, 0.02)
    assert row["head_max"] == ref["head_max"] and row["speed_max"] == ref["speed_max"]


@pytest.mark.slow  # three searches on a Dask cluster: 17 s on a loaded machine
def test_optimize_is_seeded_and_reproducible(client, tmp_path):
    def search(seed: int, out):
        opt = Optimize(
            CASE, "two-stage", ["speed_max", "head_max"], [], pop=4, gen=2, seed=seed,
            extend_end=False, overrides={"scenario.end_time": 2.0, "coupling.step": 0.02},
        )  # fmt: skip
        return opt, opt.run(client, out=out, progress=False)

    opt, a = search(7, tmp_path / "a")
    _, b = search(7, tmp_path / "b")
    _, c = search(8, None)
    cols = ["law.1.time", "law.1.opening", "law.2.time", "speed_max", "head_max"]
    assert len(a) >= 1
    pd.testing.assert_frame_equal(a[cols], b[cols])
    assert not a[cols].equals(c[cols])
    # non-dominated among every evaluation of the search
    evals = read_study(tmp_path / "a")
    evals = evals[evals["generation"] >= 0]
    assert len(evals) == 8
    s_, h_ = evals["speed_max"], evals["head_max"]
    for _, p in a.iterrows():
        no_worse = (s_ <= p["speed_max"]) & (h_ <= p["head_max"])
        better = no_worse & ((s_ < p["speed_max"]) | (h_ < p["head_max"]))
        assert not better.any()
    best = load_scenario(tmp_path / "a" / "best-speed_max.toml")
    law = best.governor.law
    row = a.loc[a["speed_max"].idxmin()]
    assert law[1] == (row["law.1.time"], row["law.1.opening"])
    assert hydrocosim.run(best).record["speed_max"] == row["speed_max"]
    assert (tmp_path / "a" / "pareto.png").stat().st_size > 1000
    assert opt.comparison is not None and len(opt.comparison) == 11


def test_calibrate_recovers_a_known_parameter(client):
    truth = 1.2e5
    target = hydrocosim.run(CASE, overrides=SHORT, K_h=truth).summary["rotor_x_max_mm"]
    cal = Calibrate([CASE], ["K_h"], {"rotor_x_max_mm": target}, overrides=SHORT)
    table = cal.run(client, progress=False)
    assert cal.best["K_h"] == pytest.approx(truth, rel=1e-4)
    assert abs(table["residual_fitted"].iloc[0]) < 1e-5 < abs(table["residual_start"].iloc[0])
    assert np.isfinite(table["fitted"]).all()


@pytest.mark.slow
def test_two_stage_pareto_set_dominates_the_papers_laws_1_1_to_1_3(client, tmp_path):
    """NSGA-II over two-stage laws around the paper's 1.x family (first stage 1-6 s to an
    opening 0.5-0.8, second stage 10-20 s; the paper's 1.1-1.3 are (4 s, 0.7/0.6/0.5), 16 s),
    at a 20-ms step (the paper's laws are run at the same step for the comparison). The
    documented command (docs/studies.md) searches the default bounds at 10 ms."""
    opt = Optimize(
        CASE, "two-stage", ["speed_rise", "head_rise"], [], pop=24, gen=16, seed=1,
        bounds={"d1": (1.0, 6.0), "y1": (0.5, 0.8), "d2": (10.0, 20.0)},
        overrides={"coupling.step": 0.02},
    )  # fmt: skip
    pareto = opt.run(client, out=tmp_path / "opt", progress=False)
    paper = opt.comparison.set_index("case")
    for case in ("1.1", "1.2", "1.3"):
        row = paper.loc[case]
        for px, py in (
            (row["speed_rise"], row["head_rise"]),  # the law run here, same settings
            (row["paper_speed_rise"], row["paper_head_rise"]),  # the values printed
        ):
            better = pareto[(pareto["speed_rise"] <= px) & (pareto["head_rise"] <= py)]
            assert len(better), f"no Pareto law dominates or equals case {case} ({px}, {py})"
        assert row["dominated_simulated"] and row["dominated_printed"]
    assert (pareto["status"] == "complete").all()


def test_sweep_cli_latin_hypercube_on_a_local_cluster(tmp_path, capsys):
    out, js = tmp_path / "lhs", tmp_path / "rows.json"
    args = ["sweep", str(CASE), "--vary", "T_w=1.8:2.2", "--vary", "K_h=1e5:2e5",
            "--sample", "lhs:3", "--seed", "2", "--jobs", "1", "--end", "0.5",
            "--out", str(out), "--json", str(js), "--no-progress"]  # fmt: skip
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "(Latin hypercube, seed 2)" in err and "dashboard: " in err
    rows = json.loads(js.read_text())
    ranges = [parse_vary("T_w=1.8:2.2", sampling=True), parse_vary("K_h=1e5:2e5", sampling=True)]
    expected = lhs_design(ranges, 3, seed=2)
    assert [{"T_w": r["T_w"], "K_h": r["K_h"]} for r in rows] == expected
    assert all(r["status"] == "complete" and r["speed_max"] > 1.0 for r in rows)
    assert (out / "plots").is_dir() and list((out / "plots").glob("*.png"))
