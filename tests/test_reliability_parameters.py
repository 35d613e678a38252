"""One validation of every parameter: what an FMU would refuse (a count that is not a whole
number, the elastic waterway's tank levels or grid, a substep that gives 1e9 substeps a step,
a law longer than the native FMUs hold, NaN in a package's law string) is refused when the
scenario or the package is read, exit 2 before any FMU starts, the complete result already in
the output folder untouched; an export refuses what its package could not run."""

from __future__ import annotations

from pathlib import Path

import pytest
from reliability_support import CLOSURE, write
from test_reliability_ssp import rewrite, ssv_edit

from hydrocosim import cli
from hydrocosim.errors import ScenarioError
from hydrocosim.interop.run import run_ssp
from hydrocosim.interop.ssp import export_ssp
from hydrocosim.unit.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
TANK = ROOT / "scenarios" / "elastic" / "surge-tank" / "decrease-10-tank.toml"


@pytest.fixture
def done(tmp_path, native_fmus):
    """A complete result in ``out``, of the closure-law case, run with the elastic waterway
    and the native FMUs (the case the bad values below are tried on)."""
    path = write(tmp_path, CLOSURE + '\n[fmus]\nkind = "native"\nwaterway = "elastic"\n')
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress", "--no-plots"]) == 0
    return path, out, {p.name: p.read_bytes() for p in out.iterdir()}


@pytest.mark.parametrize(
    "value, field, expected",
    [
        ("N_p=2.5", "--set N_p", "expected a whole number in [1, 10000], got 2.5"),
        ("moc_step=0.011", "--set moc_step", "the elastic waterway: Courant number "),
        ("substep=1e-12", "--set substep", "substep 1e-12 s gives too many substeps for a step"),
    ],
)
def test_what_an_fmu_would_refuse_is_refused_when_read(done, capsys, value, field, expected):
    """It used to start the run, end it with exit 1 and a 0-row INCOMPLETE result that pushed
    the complete one into ``.previous``."""
    path, out, before = done
    args = ["run", str(path), "--out", str(out), "--no-progress", "--set", value]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hydrocosim: error: command line: {field}: ") and expected in err, err
    assert err.count("\n") == 1
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert not out.with_name("out.previous").exists()


def test_tank_levels_are_checked_together_naming_the_level_set(tmp_path):
    """``z_max = -100`` is in its range, but below the rated tank level: the elastic model
    refuses it; so does the reader, naming the parameter that was set."""
    for name, value in (("z_max", -100.0), ("z_min", 100.0)):
        with pytest.raises(ScenarioError) as info:
            load_scenario(TANK, {f"parameters.{name}": value})
        assert info.value.field == f"parameters.{name}"
        assert "the rated tank level 60.38 m must lie between the tunnel crown" in str(info.value)


def test_a_law_longer_than_the_native_fmus_hold_is_refused_for_both_kinds(tmp_path):
    law = ", ".join(f"[{0.05 * i:.2f}, {1.0 - i / 300:.6f}]" for i in range(301))
    for kind in ("pythonfmu", "native"):
        text = CLOSURE.replace(
            "law = [[0.0, 1.0], [4.0, 0.7], [20.0, 0.0]]", f"law = [{law}]"
        ) + f'\n[fmus]\nkind = "{kind}"\n'  # fmt: skip
        with pytest.raises(ScenarioError, match=r"governor\.law: closure law has more than 256"):
            load_scenario(write(tmp_path, text))


@pytest.fixture(scope="module")
def law_package(built_fmus, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("law-pkg")
    return export_ssp(write(tmp, CLOSURE), tmp / "law.ssp", fmu_paths=built_fmus)


def test_nan_in_a_packages_law_string_is_refused_naming_the_ssv(law_package, tmp_path, capsys):
    bad = rewrite(
        law_package,
        tmp_path / "bad.ssp",
        ssv_edit("GovernorServo", "closure_law", '<ssv:String value="0 1; nan 0.7; 20 0" />'),
    )
    out = tmp_path / "o"
    assert cli.main(["run", str(bad), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "resources/GovernorServo.ssv: parameter closure_law: expected 'time opening; ...' " \
        "points: closure law times must be finite, got [0.0, nan, 20.0]" in err  # fmt: skip
    assert not out.exists()


def test_an_elastic_package_with_tank_levels_its_fmu_refuses_is_refused(native_fmus, tmp_path):
    pkg = export_ssp(
        TANK, tmp_path / "tank.ssp", overrides={"scenario.end_time": 0.1, "fmus.kind": "native"}
    )
    bad = rewrite(
        pkg,
        tmp_path / "bad.ssp",
        ssv_edit("PenstockTurbine", "z_max", '<ssv:Real value="-100.0" />'),
    )
    with pytest.raises(ScenarioError) as info:
        run_ssp(bad, write=False)
    assert "component PenstockTurbine: the rated tank level 60.38 m must lie" in str(info.value)


def test_more_load_changes_than_a_package_holds_are_refused_for_runs_and_exports(tmp_path, capsys):
    """1100 load changes ran and exported (exit 0), but the package's LoadSchedule FMU holds
    1024: the scenario is refused when read, for both (the same limit as the FMUs')."""
    changes = ", ".join(f"{{ time = {0.001 * i:.3f}, value = 0.0001 }}" for i in range(1100))
    text = (
        CLOSURE.replace("end_time = 0.1", "end_time = 1.2") + f"\n[load]\nchanges = [{changes}]\n"
    )
    path = write(tmp_path, text)
    out = tmp_path / "p.ssp"
    for args in (["export", str(path), "-o", str(out)], ["run", str(path), "--out", str(out)]):
        assert cli.main(args) == 2
        err = capsys.readouterr().err
        assert f"{path}: load.changes: the load schedule has more than 1024 changes" in err
        assert not out.exists()
