"""One validation of every parameter: what an FMU would refuse (a count that is not a whole
number, the elastic waterway's tank levels or grid, a substep that gives 1e9 substeps a step,
a law longer than the native FMUs hold, NaN in a package's law string) is refused when the
scenario or the package is read, exit 2 before any FMU starts, the complete result already in
the output folder untouched; an export refuses what its package could not run."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from reliability_support import CLOSURE, write
from test_reliability_ssp import rewrite, ssv_edit

from hydrocosim import cli
from hydrocosim.errors import ScenarioError
from hydrocosim.fmus.physics.parameters import limits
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
    n = limits().law_points
    law = ", ".join(f"[{0.05 * i:.2f}, {1.0 - i / (n + 1):.6f}]" for i in range(n + 1))
    for kind in ("pythonfmu", "native"):
        text = CLOSURE.replace(
            "law = [[0.0, 1.0], [4.0, 0.7], [20.0, 0.0]]", f"law = [{law}]"
        ) + f'\n[fmus]\nkind = "{kind}"\n'  # fmt: skip
        with pytest.raises(ScenarioError, match=rf"governor\.law: closure law has more than {n}"):
            load_scenario(write(tmp_path, text))


@pytest.fixture(scope="module")
def law_package(built_fmus, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("law-pkg")
    return export_ssp(write(tmp, CLOSURE), tmp / "law.ssp", fmu_paths=built_fmus)


def law_time(value: str):
    """An edit of a package: the closure law's second time set to ``value``."""

    def edit(name: str, data: bytes) -> bytes:
        if name != "resources/GovernorServo.ssv":
            return data
        pattern = r'(name="closure_law_time\[2\]">\s*)<ssv:Real value="[^"]*" />'
        text = data.decode()
        assert re.search(pattern, text)
        return re.sub(pattern, rf'\1<ssv:Real value="{value}" />', text).encode()

    return edit


@pytest.mark.parametrize(
    "value, expected",
    [
        ("nan", "parameter closure_law_time[2]: nan is not a number this field takes"),
        ("30.0", "component GovernorServo: closure law times must increase strictly, got "
                 "[0.0, 30.0, 20.0]"),
    ],
)  # fmt: skip
def test_a_packages_law_its_fmu_refuses_is_refused_naming_the_ssv(
    law_package, tmp_path, capsys, value, expected
):
    """NaN in the law, or its times out of order: the run started and ended with exit 1 and
    0 rows; refused now when the package is read, naming the parameter set."""
    bad = rewrite(law_package, tmp_path / "bad.ssp", law_time(value))
    out = tmp_path / "o"
    assert cli.main(["run", str(bad), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: resources/GovernorServo.ssv: " in err and expected in err, err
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
    """More load changes than the LoadSchedule FMU holds: the run and the export went ahead
    (exit 0), the package failed; the scenario is refused when read, for both (the FMUs'
    limit)."""
    n = limits().load_changes
    changes = ", ".join(f"{{ time = {0.001 * i:.3f}, value = 0.0001 }}" for i in range(n + 1))
    text = CLOSURE + f"\n[load]\nchanges = [{changes}]\n"
    path = write(tmp_path, text)
    out = tmp_path / "p.ssp"
    for args in (["export", str(path), "-o", str(out)], ["run", str(path), "--out", str(out)]):
        assert cli.main(args) == 2
        err = capsys.readouterr().err
        assert f"{path}: load.changes: the load schedule has more than {n} changes" in err
        assert not out.exists()
