"""The kinds of FMU parameter beyond Real and Boolean (hydrocosim.fmus.variables), in both kinds
of FMU: Integers (counts, choices), FMI Enumerations and fixed-size Real arrays, with their
limits in the model description and the same value references in FMI 2.0 and 3.0.

The FMUs declare their choices as Integers (``interface.CHOICE``); the FMI Enumeration form,
which another block may use for a selector, is built here by switching ``CHOICE``: the pythonfmu
shells write and serve it, the native FMUs too, and the master sets it (Integer in FMI 2.0,
Int64 in FMI 3.0) to the same numbers as the Integer form."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from hydrocosim.fmus import interface
from hydrocosim.fmus.native import build_native_fmus
from hydrocosim.fmus.physics.governor import ClosureLaw
from hydrocosim.fmus.variables import (
    Enumeration,
    Variable,
    range_attributes,
    scalars,
    start_text,
    value_problem,
    value_references,
)
from hydrocosim.unit.runner import run_scenario

COLOURS = Enumeration("Colour", ("red", "light_blue"), ("warm", "cold"), ("red", "light-blue"))


def test_an_enumeration_maps_labels_and_values():
    assert (COLOURS.value("light-blue"), COLOURS.value("light_blue"), COLOURS.label(1)) == (
        2,
        2,
        "red",
    )
    assert COLOURS.choices() == "1 (red), 2 (light-blue)"
    with pytest.raises(ValueError, match="expected one of red, light-blue, got 'green'"):
        COLOURS.value("green")


def test_values_are_checked_against_the_declared_limits():
    choice = Variable("c", "Integer", "parameter", "", start=1, enumeration=COLOURS)
    count = Variable("n", "Integer", "parameter", "", start=0, min=0, max=4)
    array = Variable("a", "Real", "parameter", "", "pu", (0.0,) * 4, min=0.0, max=1.0, size=4)
    assert choice.bounds == (1, 2) and range_attributes(choice) == {"min": "1", "max": "2"}
    assert value_problem(choice, 3) == "expected one of 1 (red), 2 (light-blue), got 3"
    assert value_problem(choice, True) is not None  # a Boolean is no item
    assert value_problem(count, 5) == "expected a number in [0, 4], got 5"
    assert value_problem(count, 2.0) == "expected an integer in [0, 4], got 2.0"
    assert value_problem(array, 1.5) == "expected a number in [0, 1], got 1.5"
    assert value_problem(array, math.nan).startswith("nan is not a number")
    assert value_problem(array, 1.0) is None
    assert start_text(array, array.start) == "0.0 0.0 0.0 0.0"
    # an array takes one value reference per element, in both FMI versions
    assert value_references([count, array, choice]) == [0, 1, 5]
    assert [name for name, *_ in scalars([count, array])] == ["n", "a[1]", "a[2]", "a[3]", "a[4]"]
    with pytest.raises(ValueError, match="needs its enumeration type"):
        Variable("e", "Enumeration", "parameter", "")
    with pytest.raises(ValueError, match="only Real parameters are arrays"):
        Variable("i", "Integer", "parameter", "", start=(0,), size=1)


def test_the_closure_law_and_the_load_schedule_are_counted_arrays():
    gov = {v.name: v for v in interface.block_parameters("GovernorServo")}
    assert (gov["closure_law_points"].min, gov["closure_law_points"].max) == (1, 64)
    assert gov["closure_law_time"].size == gov["closure_law_opening"].size == 64
    assert gov["closure_law_opening"].bounds == (0.0, 1.0)
    assert gov["mode"].enumeration is interface.GOVERNOR_MODE and gov["mode"].type == "Integer"
    load = {v.name: v for v in interface.block_parameters("LoadSchedule")}
    assert (load["change_count"].min, load["change_count"].max, load["change_ramp"].min) == (
        0,
        64,
        0.0,
    )
    assert not [
        v.name
        for block in interface.DESCRIPTIONS
        for v in interface.block_variables(block)
        if v.type == "String"
    ]


@pytest.fixture
def enumerations(monkeypatch):
    """The choices declared as FMI Enumerations."""
    monkeypatch.setattr(interface, "CHOICE", "Enumeration")


def _typed(root: ET.Element, fmi: int) -> dict[str, ET.Element]:
    if fmi == 2:
        return {sv.get("name"): sv[0] for sv in root.iter("ScalarVariable")}
    return {v.get("name"): v for v in root.find("ModelVariables")}


@pytest.mark.parametrize("fmi", [2, pytest.param(3, marks=pytest.mark.extra("interop"))])
def test_the_pythonfmu_shells_write_and_serve_enumerations(enumerations, fmi):
    if fmi == 2:
        from hydrocosim.fmus.slaves.hydrocosim_governor_servo import GovernorServo
    else:
        from hydrocosim.fmus.slaves3.hydrocosim3_governor_servo import GovernorServo
    slave = GovernorServo(instance_name="e")
    root = slave.to_xml()
    typed = _typed(root, fmi)
    assert (
        typed["mode"].tag == "Enumeration" and typed["mode"].get("declaredType") == "GovernorMode"
    )
    assert typed["mode"].get("start") == "1"
    items = root.find("TypeDefinitions")
    assert items is not None
    names = [i.get("name") for i in items.iter("Item")]
    assert names == ["deviation", "per_unit", "pid", "law"]
    vr = {v.name: ref for ref, v in slave.vars.items()}
    get = slave.get_integer if fmi == 2 else slave.get_int64
    set_ = slave.set_integer if fmi == 2 else slave.set_int64
    set_([vr["mode"]], [2])
    assert get([vr["mode"], vr["formulation"]]) == [2, 1]
    with pytest.raises(ValueError, match="parameter mode = 3 refused: expected one of 1 \\(pid\\)"):
        set_([vr["mode"]], [3])


@pytest.fixture(scope="module")
def per_unit_law(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("scenario") / "law.toml"
    path.write_text(
        '[scenario]\ncase = "law"\nformulation = "per-unit"\nparameter_set = "fit5"\n'
        'end_time = 0.3\n[governor]\nmode = "law"\nlaw = [[0.0, 1.0], [0.2, 0.8], [2.0, 0.0]]\n'
        '[fmus]\nkind = "native"\n'
    )
    return path


@pytest.mark.parametrize("fmi", [2, 3])
def test_native_enumerations_validate_and_run_as_the_integers(
    enumerations, fmi, tmp_path, per_unit_law, native_fmus, native_fmus3
):
    built = build_native_fmus(tmp_path, fmi, models=["GovernorServo"], windows=False)
    path = built["GovernorServo"]
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    mode = next(v for v in md.modelVariables if v.name == "mode")
    assert mode.type == "Enumeration" and mode.declaredType.name == "GovernorMode"
    integers = native_fmus if fmi == 2 else native_fmus3
    reference = run_scenario(per_unit_law, {"fmus.fmi": fmi}, write=False).frame
    paths = {**integers, "GovernorServo": path}
    frame = run_scenario(per_unit_law, {"fmus.fmi": fmi}, write=False, fmu_paths=paths).frame
    assert np.array_equal(frame.to_numpy(), reference.to_numpy())
    assert frame["GovernorServo.opening"].iloc[-1] < 0.8  # the law, per unit


def test_a_pythonfmu_fmu_refuses_unsorted_law_times_entering_initialisation(built_fmus):
    """The values together: checked where the law is built; the host gets an error status
    (pythonfmu's only one for a raising Python call is Fatal) and the message in the log."""
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    path = str(built_fmus["GovernorServo"])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    logged: list[str] = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda e, i, s, c, m: logged.append(m.decode()))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(path),
        modelIdentifier="GovernorServo",
        instanceName="unsorted",
    )
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.setInteger([vr["mode"], vr["closure_law_points"]], [2, 3])  # law, three points
    fmu.setReal([vr[f"closure_law_time[{i}]"] for i in (1, 2, 3)], [0.0, 5.0, 4.0])
    with pytest.raises(FMICallException) as info:
        fmu.enterInitializationMode()
    assert info.value.status >= 3
    assert any(
        "closure law times must increase strictly, got [0.0, 5.0, 4.0]" in m for m in logged
    ), logged


def test_the_scenario_reader_refuses_a_law_beyond_the_arrays(tmp_path, capsys):
    from hydrocosim import cli

    points = ", ".join(f"[{t}.0, {1 - t / 65:.6f}]" for t in range(65))
    path = tmp_path / "long-law.toml"
    path.write_text(
        '[scenario]\ncase = "long"\nformulation = "per-unit"\nend_time = 1.0\n'
        f'[governor]\nmode = "law"\nlaw = [{points}]\n'
    )
    assert cli.main(["run", str(path), "--no-progress", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    # the law's own limit, [limits] law_points: the size of the FMUs' arrays
    assert err == f"hydrocosim: error: {path}: governor.law: closure law has more than 64 points"
    assert not (tmp_path / "o").exists()


def test_an_fmu_of_hydrocosim_0_2_gets_its_string_forms(tmp_path):
    """A GovernorServo FMU named in [fmus] that still takes formulation, mode and closure_law
    as Strings (hydrocosim 0.2) gets them so; the FMUs of now get Integers and arrays."""
    from orchestrator_mocks import make_model

    from hydrocosim.fmus.physics.parameters import catalogue
    from hydrocosim.unit.runner import block_parameters
    from hydrocosim.unit.scenario import Scenario

    cat = {p.name: p.value for p in catalogue().values() if p.block == "GovernorServo"}
    old = cat | {"formulation": "deviation", "mode": "pid", "closure_law": "", "substep": 0.005}
    new = cat | {"formulation": 1, "mode": 1, "closure_law_points": 3, "substep": 0.005}
    new |= {f"closure_law_{a}[{i}]": 0.0 for a in ("time", "opening") for i in range(1, 65)}
    law = [(0.0, 1.0), (4.0, 0.7), (20.0, 0.0)]
    scenario = Scenario.closure_law(law, end_time=1.0)
    given = {}
    for version, params in (("0.2", old), ("now", new)):
        model = make_model("GovernorServo", {}, {}, params)
        given[version] = block_parameters(scenario, {"GovernorServo": model}, None)["GovernorServo"]
    assert (given["0.2"]["formulation"], given["0.2"]["mode"]) == ("per-unit", "law")
    assert given["0.2"]["closure_law"] == ClosureLaw.from_points(law).to_text()
    assert (given["now"]["formulation"], given["now"]["mode"]) == (2, 2)
    assert given["now"]["closure_law_points"] == 3 and given["now"]["closure_law_opening[2]"] == 0.7
