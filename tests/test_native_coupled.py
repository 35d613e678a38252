"""The native FMUs in the coupled runs: all-native and mixed systems (a native Shafting or
GovernorServo among pythonfmu neighbours) give the pythonfmu system's results to 1e-9 relative
(in practice to rounding); so does the elastic waterway (the native ElasticPenstockTurbine), on
every record key; FMI 3.0 native FMUs give the FMI 2.0 ones' bit for bit; an SSP export of a
native system has no Python FMU in it (the native LoadSchedule carries a load step), runs in
the master exactly like its scenario and in libcosim and ecos; and, as a slow test, every
record of the paper suite with ``--fmus native`` equals the pythonfmu suite's."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from interop_support import (
    SCENARIOS,
    max_abs_diff,
    require_ecos,
    require_libcosim,
    short_scenario,
)

from hydrocosim.cli import main
from hydrocosim.interop.run import run_ssp, ssp_execution
from hydrocosim.interop.ssp import export_ssp, extract_fmus, read_ssp, ssp_temp_dir
from hydrocosim.interop.tools import LaggedJacobiAlgorithm, run_ecos, run_libcosim
from hydrocosim.unit.runner import run_scenario

REL = 1e-9


def assert_same_results(frame, reference, rel: float = REL) -> None:
    """Every column of ``frame`` equals ``reference``'s to ``rel`` relative (to the column's
    largest magnitude, at least 1 for the per-unit quantities)."""
    assert list(frame.columns) == list(reference.columns)
    assert len(frame) == len(reference)
    for column in reference.columns:
        scale = float(np.abs(reference[column]).max())
        assert max_abs_diff(frame[column], reference[column]) <= rel * max(scale, 1e-300), column


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("coupled")
    return {kind: short_scenario(tmp, kind, end=3.0) for kind in ("steady", "load", "closure")}


@pytest.fixture(scope="module")
def python_runs(scenarios, built_fmus):
    return {
        kind: run_scenario(path, fmu_paths=built_fmus, write=False).result.frame
        for kind, path in scenarios.items()
    }


@pytest.mark.parametrize("kind", ["steady", "load", "closure"])
def test_native_system_gives_the_pythonfmu_results(scenarios, python_runs, native_fmus, kind):
    out = run_scenario(scenarios[kind], {"fmus.kind": "native"}, write=False)
    assert out.result.complete, out.result.message
    assert all("native" in tool for tool in _generation_tools(out))
    assert_same_results(out.result.frame, python_runs[kind])


def _generation_tools(out) -> list[str]:
    """The generation tool of each FMU the run used."""
    from fmpy import read_model_description

    from hydrocosim.unit.fmu_sets import resolve_fmu_paths

    paths = resolve_fmu_paths(out.scenario, out.scenario_file)
    return [read_model_description(str(p)).generationTool for p in paths.values()]


@pytest.mark.parametrize(
    "mix",
    [
        {"fmus.Shafting": "native"},
        {"fmus.GovernorServo": "native"},
        {"fmus.kind": "native", "fmus.PenstockTurbine": "pythonfmu"},
    ],
    ids=["native-shafting", "native-governor", "python-turbine"],
)
def test_mixed_systems_give_the_pythonfmu_results(scenarios, python_runs, built_fmus, mix):
    given = {b: p for b, p in built_fmus.items() if f"fmus.{b}" not in mix}
    if mix.get("fmus.kind") == "native":
        given = {"PenstockTurbine": built_fmus["PenstockTurbine"]}
    for kind in ("load", "closure"):
        out = run_scenario(scenarios[kind], mix, fmu_paths=given, write=False)
        assert out.result.complete, out.result.message
        assert_same_results(out.result.frame, python_runs[kind])


def test_native_fmi3_system_equals_the_fmi2_one_bit_for_bit(scenarios, native_fmus, native_fmus3):
    for kind in ("load", "closure"):
        two = run_scenario(scenarios[kind], {"fmus.kind": "native"}, write=False).result.frame
        three = run_scenario(
            scenarios[kind], {"fmus.kind": "native", "fmus.fmi": 3}, write=False
        ).result.frame
        assert np.array_equal(two.to_numpy(), three.to_numpy())


ELASTIC = SCENARIOS / "elastic"


@pytest.mark.parametrize(
    "scenario",
    [
        ELASTIC / "closure" / "case-1.1.toml",
        ELASTIC / "surge-tank" / "case-1.1-throttled.toml",
        ELASTIC / "load" / "decrease-10.toml",
    ],
    ids=["reservoir", "throttled-tank", "load-step"],
)
def test_elastic_waterway_native_gives_the_pythonfmu_run(scenario, built_fmus, native_fmus):
    """``waterway = "elastic"`` with ``fmus.kind = "native"``: the native ElasticPenstockTurbine
    in the PenstockTurbine place; every column and every key of the record and the summary
    equals the pythonfmu run's to 1e-9 relative (the elastic block's own outputs bit for
    bit)."""
    short = {"scenario.end_time": 6.0}
    native = run_scenario(scenario, {**short, "fmus.kind": "native"}, write=False)
    python = run_scenario(scenario, short, fmu_paths=built_fmus, write=False)
    assert native.complete and python.complete, native.result.message
    assert all("native" in tool for tool in _generation_tools(native))
    assert native.summary["waterway"] == "elastic"
    assert_same_results(native.frame, python.frame)
    for column in ("PenstockTurbine.head", "PenstockTurbine.flow", "PenstockTurbine.tank_level"):
        assert np.array_equal(native.frame[column].to_numpy(), python.frame[column].to_numpy())
    compared = 0
    for a, b in ((native.record, python.record), (native.summary, python.summary)):
        assert a.keys() == b.keys()
        for key, value in b.items():
            if isinstance(value, float):
                assert a[key] == pytest.approx(value, rel=REL, abs=1e-12), key
                compared += 1
            elif isinstance(value, list) and all(isinstance(v, float) for v in value):
                assert a[key] == pytest.approx(value, rel=REL, abs=1e-12), key
            else:
                assert a[key] == value, key
    assert compared > 30  # the record's maxima and the summary's figures


@pytest.mark.parametrize("verb", ["run", "suite", "steps", "export"])
def test_fmi_option_sets_the_fmi_version_as_fmus_sets_the_kind(verb):
    from hydrocosim.cli import _overrides, build_parser

    extra = ["-o", "x.ssp"] if verb == "export" else []
    args = build_parser().parse_args([verb, "x.toml", *extra, "--fmus", "native", "--fmi", "3"])
    assert _overrides(args) == {"fmus.kind": "native", "fmus.fmi": 3}
    assert "fmus.fmi" not in _overrides(build_parser().parse_args([verb, "x.toml", *extra]))
    with pytest.raises(SystemExit):
        build_parser().parse_args([verb, "x.toml", *extra, "--fmi", "4"])


def test_fmi_3_from_the_command_line(scenarios, native_fmus3, tmp_path, capsys):
    """``run --fmus native --fmi 3`` gives the FMI 2.0 run's numbers bit for bit; ``export
    --fmus native --fmi 3`` writes a package of FMI 3.0 native FMUs, its LoadSchedule too."""
    records = {}
    for fmi in (2, 3):
        out = tmp_path / f"fmi{fmi}"
        argv = ["run", str(scenarios["load"]), "--fmus", "native", "--fmi", str(fmi)]
        argv += ["--out", str(out), "--no-plots", "--no-progress", "--json", f"{out}.json"]
        assert main(argv) == 0
        records[fmi] = json.loads(Path(f"{out}.json").read_text())
    assert records[3] == records[2]
    ssp = tmp_path / "load3.ssp"
    argv = ["export", str(scenarios["load"]), "-o", str(ssp), "--fmus", "native", "--fmi", "3"]
    assert main(argv) == 0
    models = _package_models(ssp)
    assert {m.modelName for m in models} >= {"LoadSchedule", "Shafting"}
    assert all(m.fmiVersion == "3.0" and "native" in m.generationTool for m in models)


def test_the_bundled_mixed_scenario_runs(built_fmus, native_fmus):
    """scenarios/interop/c-governor-decrease-5.toml: the native governor among pythonfmu
    blocks, shortened; the same as the all-pythonfmu run."""
    scenario = SCENARIOS / "interop" / "c-governor-decrease-5.toml"
    short = {"scenario.end_time": 3.0, "load.changes": [{"time": 1.0, "value": -0.05}]}
    python = {b: p for b, p in built_fmus.items() if b != "GovernorServo"}
    mixed = run_scenario(scenario, short, fmu_paths=python, write=False)
    reference = run_scenario(
        scenario, {**short, "fmus.GovernorServo": "pythonfmu"}, fmu_paths=built_fmus, write=False
    )
    assert mixed.result.complete
    assert mixed.result.frame["GovernorServo.opening"].abs().max() > 1e-3  # the governor acts
    assert_same_results(mixed.result.frame, reference.result.frame)


# -- SSP: a native system in libcosim and ecos ----------------------------------------------------

COLUMNS = ["Shafting.speed", "Shafting.x1", "Shafting.y1", "PenstockTurbine.head"]


@pytest.fixture(scope="module")
def native_packages(scenarios, native_fmus, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("native-ssp")
    return {
        kind: export_ssp(scenarios[kind], tmp / f"{kind}.ssp", {"fmus.kind": "native"})
        for kind in ("steady", "load", "closure")
    }


@pytest.mark.parametrize("kind", ["steady", "load", "closure"])
def test_native_ssp_package_holds_no_python_fmu(native_packages, kind):
    """Every FMU of the package, the LoadSchedule of the load step too, is a native one."""
    models = _package_models(native_packages[kind])
    names = {m.modelName for m in models}
    assert names == {"PenstockTurbine", "GovernorServo", "Shafting"} | (
        {"LoadSchedule"} if kind == "load" else set()
    )
    for m in models:
        assert m.generationTool.startswith("hydrocosim") and "native" in m.generationTool
        assert "pythonfmu" not in m.generationTool.lower()
        assert not m.coSimulation.needsExecutionTool


def test_pythonfmu_packages_keep_the_pythonfmu_load_schedule(scenarios, built_fmus, tmp_path):
    ssp = export_ssp(scenarios["load"], tmp_path / "load.ssp", fmu_paths=built_fmus)
    tools = {m.modelName: m.generationTool for m in _package_models(ssp)}
    assert tools["LoadSchedule"].startswith("PythonFMU")


@pytest.mark.parametrize(
    "coupling",
    ["", 'scheme = "jacobi"\nextrapolation = "linear"\n'],
    ids=["jacobi", "jacobi+extrapolation"],
)
def test_native_load_step_package_runs_exactly_like_the_scenario(scenarios, tmp_path, coupling):
    """``hydrocosim export --fmus native`` and ``hydrocosim run exported.ssp`` of a load step:
    the native LoadSchedule gives the load manipulator's values (and the package's load jumps
    restart the extrapolation), so every column equals the scenario run's to the last bit
    (the mirror of tests/test_interop_ssp.py for the pythonfmu packages)."""
    scenario = tmp_path / "load.toml"
    scenario.write_text(
        scenarios["load"].read_text().replace("[coupling]\n", "[coupling]\n" + coupling)
    )
    ssp = tmp_path / "load.ssp"
    assert main(["export", str(scenario), "-o", str(ssp), "--fmus", "native"]) == 0
    assert "LoadSchedule" in read_ssp(ssp).components
    out = run_ssp(ssp, write=False)
    assert out.result.complete, out.result.message
    ref = run_scenario(scenario, {"fmus.kind": "native"}, write=False).result.frame
    for column in ref.columns:
        assert np.array_equal(out.result.frame[column].to_numpy(), ref[column].to_numpy()), column
    speed = ref["Shafting.speed"].to_numpy()
    assert speed[-1] - speed[90] > 1e-4  # the load step did act


def lagged(ssp: Path, **options):
    system = read_ssp(ssp)
    with ssp_temp_dir() as tmp:
        execution = ssp_execution(
            system, extract_fmus(ssp, tmp), LaggedJacobiAlgorithm(system.order(), **options)
        )
        return execution.run().frame


@pytest.mark.parametrize("kind", ["steady", "load", "closure"])
def test_native_ssp_package_runs_in_libcosim(native_packages, kind):
    require_libcosim()
    ssp = native_packages[kind]
    assert all(
        "native" in m.generationTool for m in _package_models(ssp)
    )  # the package carries the native FMUs
    tool = run_libcosim(ssp, variables=COLUMNS)
    model = lagged(ssp).iloc[1:].reset_index(drop=True)  # libcosim rows are t_1..t_N
    for column in COLUMNS:
        scale = max(1.0, float(np.abs(model[column]).max()))
        assert max_abs_diff(tool[column], model[column]) <= 1e-12 * scale, column


@pytest.mark.parametrize("kind", ["steady", "load", "closure"])
def test_native_ssp_package_runs_in_ecos(native_packages, kind):
    require_ecos()
    ssp = native_packages[kind]
    tool = run_ecos(ssp, variables=COLUMNS)
    model = lagged(ssp, refresh=True)
    for column in COLUMNS:
        scale = max(1.0, float(np.abs(model[column]).max()))
        assert max_abs_diff(tool[column], model[column]) <= 1e-12 * scale, column


def _package_models(ssp: Path):
    import zipfile

    from fmpy import read_model_description

    out = []
    with zipfile.ZipFile(ssp) as zf, ssp_temp_dir() as tmp:
        for name in zf.namelist():
            if name.endswith(".fmu"):
                zf.extract(name, tmp)
                out.append(read_model_description(str(Path(tmp) / name)))
    return out


# -- the paper suite ------------------------------------------------------------------------------


@pytest.mark.slow
def test_every_record_of_the_paper_suite_is_the_pythonfmu_one(tmp_path, native_fmus):
    """``hydrocosim suite scenarios/ --fmus native --json``: every record equals the pythonfmu
    suite's to 1e-9 relative, the elastic-waterway scenarios (scenarios/elastic, the native
    ElasticPenstockTurbine) included; both suites exit 0."""
    from hydrocosim.unit.scenario import load_scenario

    records, codes = {}, {}
    # the paper's cases (the plants of scenarios/plant: tests/test_plant_runs.py)
    folders = [str(p) for p in sorted(SCENARIOS.iterdir()) if p.is_dir() and p.name != "plant"]
    for kind in ("pythonfmu", "native"):
        codes[kind] = main(
            [
                "suite",
                *folders,
                "--fmus",
                kind,
                "--jobs",
                "2",
                "--out",
                str(tmp_path / kind),
                "--json",
                str(tmp_path / f"{kind}.json"),
                "--no-plots",
                "--no-progress",
            ]
        )
        records[kind] = json.loads((tmp_path / f"{kind}.json").read_text())
    assert codes == {"pythonfmu": 0, "native": 0}
    assert len(records["native"]) == len(records["pythonfmu"]) >= 50
    elastic = compared = 0
    for a, b in zip(records["native"], records["pythonfmu"], strict=True):
        assert a["scenario"] == b["scenario"]
        assert a.keys() == b.keys()
        for key, value in b.items():
            if isinstance(value, float) or (
                isinstance(value, list) and all(isinstance(v, float) for v in value)
            ):
                assert a[key] == pytest.approx(value, rel=REL, abs=1e-12), (b["case"], key)
            else:
                assert a[key] == value, (b["case"], key)
        compared += 1
        # records name the scenario relative to the scenarios folder
        elastic += load_scenario(SCENARIOS / b["scenario"]).fmus.waterway == "elastic"
    assert compared >= 50 and elastic >= 21  # scenarios/elastic: 11 closures, 7 loads, 3 tanks
