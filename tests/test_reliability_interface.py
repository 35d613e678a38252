"""Swapped FMUs: an FMU whose interface does not match (missing variable, wrong
causality, wrong unit) is refused before the run starts, with the mismatch named."""

from __future__ import annotations

from pathlib import Path

import pytest
from orchestrator_mocks import MOCK_PATHS, MockSimulator, mock_factory
from reliability_support import CLOSURE, edit_fmu, variable_edit, write

from hydrocosim import cli
from hydrocosim.cosim.connections import check_interface
from hydrocosim.cosim.model import VariableInfo
from hydrocosim.cosim.simulators import FMUSimulator
from hydrocosim.errors import EXIT_BAD_INPUT, InvalidConnectionError
from hydrocosim.unit.interface import UNIT_INTERFACE
from hydrocosim.unit.runner import run_scenario

SWAPS = {  # block, edit of its model description, what the error must say
    "missing output": (
        "Shafting",
        variable_edit("omega", 'name="omega"', 'name="omega_shaft"'),
        "Shafting (FMU {fmu}) has no variable 'omega'; expected a real output [rad/s]",
    ),
    "missing exchanged output": (
        "Shafting",
        variable_edit("speed", 'name="speed"', 'name="rotor_speed"'),
        "Shafting (FMU {fmu}) has no variable 'speed'; expected a real output [pu]",
    ),
    "wrong causality": (
        "Shafting",
        variable_edit("head", 'causality="input"', 'causality="parameter" variability="fixed"'),
        "Shafting.head (FMU {fmu}) has causality 'parameter'; expected 'input'",
    ),
    "wrong unit": (
        "Shafting",
        variable_edit("torque", 'unit="pu"', 'unit="N.m"'),
        "Shafting.torque (FMU {fmu}) has unit 'N.m'; expected 'pu'",
    ),
    "wrong unit of a recorded output": (
        "Shafting",
        variable_edit("x1", 'unit="m"', 'unit="1"'),
        "Shafting.x1 (FMU {fmu}) has unit '1'; expected 'm'",
    ),
    "wrong governor unit": (
        "GovernorServo",
        variable_edit("angular_acceleration", 'unit="1/s"', 'unit="pu"'),
        "GovernorServo.angular_acceleration (FMU {fmu}) has unit 'pu'; expected '1/s'",
    ),
}


@pytest.fixture(scope="module")
def swapped(built_fmus, tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("swapped")
    fmus = built_fmus
    out = {}
    for kind, (block, edit, _) in SWAPS.items():
        out[kind] = edit_fmu(fmus[block], folder / f"{kind.replace(' ', '-')}.fmu", edit)
    return out


@pytest.fixture
def no_instantiation(monkeypatch):
    """Fail the test if any FMU gets instantiated."""

    def setup(self, *args, **kwargs):
        pytest.fail(f"{self.name} was instantiated: the check must come before the run")

    monkeypatch.setattr(FMUSimulator, "setup", setup)


@pytest.mark.parametrize("kind", list(SWAPS))
def test_swapped_fmu_with_another_interface_is_refused_before_the_run(
    built_fmus, tmp_path, swapped, no_instantiation, kind
):
    block, _, expected = SWAPS[kind]
    fmu = swapped[kind]
    scenario = write(tmp_path, CLOSURE + f'\n[fmus]\n{block} = "{fmu}"\n')
    out = tmp_path / "out"
    with pytest.raises(InvalidConnectionError) as exc:
        run_scenario(scenario, out_dir=out, fmu_paths=built_fmus)
    text = str(exc.value)
    assert expected.format(fmu=fmu) in text, text
    # the scenario file and the field that named the FMU
    prefix = f"{scenario}: fmus.{block}: expected an FMU with the interface of {block}: "
    assert text.startswith(prefix + "interface mismatch: ") and len(text.splitlines()) == 1
    assert exc.value.exit_code == EXIT_BAD_INPUT
    assert not out.exists()


def test_cli_refuses_a_swapped_fmu_with_exit_2_and_one_line(
    built_fmus, tmp_path, swapped, capsys, monkeypatch, no_instantiation
):
    import hydrocosim.fmus.build

    monkeypatch.setattr(hydrocosim.fmus.build, "ensure_fmus", lambda *a, **k: dict(built_fmus))
    scenario = write(tmp_path, CLOSURE + f'\n[fmus]\nShafting = "{swapped["wrong unit"]}"\n')
    assert cli.main(["run", str(scenario), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hydrocosim: error: {scenario}: fmus.Shafting: expected an FMU with")
    assert "interface mismatch: " in err and err.count("\n") == 1
    assert "Shafting.torque" in err and "'N.m'; expected 'pu'" in err
    assert "Traceback" not in err


def test_every_mismatch_is_listed_at_once():
    mocks = mock_factory()
    models = {b: mocks(b, MOCK_PATHS[b]).model for b in UNIT_INTERFACE}
    shaft = models["Shafting"].variables
    shaft["omega"] = VariableInfo("omega", shaft["omega"].value_reference, "output", "Real", "1/s")
    shaft["head"] = VariableInfo("head", shaft["head"].value_reference, "local", "Real", "pu")
    shaft["x2"] = VariableInfo("x2", shaft["x2"].value_reference, "output", "Integer", "m")
    del shaft["y2"]
    with pytest.raises(InvalidConnectionError) as exc:
        check_interface(models, UNIT_INTERFACE)
    text = str(exc.value)
    for part in (
        "Shafting.omega has unit '1/s'; expected 'rad/s'",
        "Shafting.head has causality 'local'; expected 'input'",
        "Shafting.x2 is of type Integer; expected a real output",
        "Shafting has no variable 'y2'; expected a real output [m]",
    ):
        assert part in text, text


def test_a_mock_block_with_a_wrong_unit_is_refused_by_the_runner(tmp_path):
    def factory(name: str, path: Path) -> MockSimulator:
        sim = mock_factory()(name, path)
        if name == "PenstockTurbine":
            v = sim.model.variables["head"]
            sim.model.variables["head"] = VariableInfo(
                "head", v.value_reference, "output", "Real", "m"
            )
        return sim

    with pytest.raises(
        InvalidConnectionError,
        match=r"PenstockTurbine\.head has unit 'm'; "
        r"expected 'pu'",
    ):
        run_scenario(write(tmp_path, CLOSURE), write=False, fmu_paths=MOCK_PATHS, factory=factory)
