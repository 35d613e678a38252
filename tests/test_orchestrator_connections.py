"""Connection checks: ends exist, causality output → input, real type, same unit."""

from __future__ import annotations

import dataclasses

import pytest
from orchestrator_mocks import unit_mocks

from hydrocosim.cosim.connections import Connection, VariableRef, check_connections
from hydrocosim.cosim.model import read_model_info
from hydrocosim.errors import InvalidConnectionError
from hydrocosim.unit.interface import unit_connections


@pytest.fixture
def models():
    return {n: s.model for n, s in unit_mocks().items()}


def test_unit_connections_pass(models):
    check_connections(models, unit_connections(), [VariableRef("Shafting", "load_torque")])


def test_wrong_variable_name_is_named_with_the_choices(models):
    bad = [Connection.parse("PenstockTurbine.tork", "Shafting.torque")]
    with pytest.raises(InvalidConnectionError) as exc:
        check_connections(models, bad)
    msg = str(exc.value)
    assert "PenstockTurbine.tork does not exist" in msg
    assert "outputs of PenstockTurbine: torque, flow, head" in msg
    assert "\n" not in msg


def test_wrong_block_name(models):
    with pytest.raises(InvalidConnectionError, match="block 'Turbine' does not exist"):
        check_connections(models, [Connection.parse("Turbine.torque", "Shafting.torque")])


def test_wrong_causality(models):
    bad = [Connection.parse("Shafting.torque", "PenstockTurbine.speed")]
    with pytest.raises(
        InvalidConnectionError,
        match=r"source Shafting.torque has causality 'input'; expected 'output'",
    ):
        check_connections(models, bad)
    bad = [Connection.parse("Shafting.speed", "PenstockTurbine.torque")]
    with pytest.raises(
        InvalidConnectionError, match=r"target PenstockTurbine.torque has causality 'output'"
    ):
        check_connections(models, bad)


def test_unit_mismatch(models):
    bad = [Connection.parse("Shafting.angular_acceleration", "PenstockTurbine.speed")]
    with pytest.raises(
        InvalidConnectionError,
        match=r"unit of Shafting.angular_acceleration is '1/s' but "
        r"PenstockTurbine.speed expects 'pu'",
    ):
        check_connections(models, bad)


def test_input_driven_twice_and_master_input_connected(models):
    bad = [
        Connection.parse("Shafting.speed", "PenstockTurbine.speed"),
        Connection.parse("GovernorServo.opening", "PenstockTurbine.speed"),
    ]
    with pytest.raises(InvalidConnectionError, match=r"already driven by Shafting\.speed"):
        check_connections(models, bad)
    conns = [Connection.parse("PenstockTurbine.torque", "Shafting.load_torque")]
    with pytest.raises(InvalidConnectionError, match=r"master-driven input Shafting\.load_torque"):
        check_connections(models, conns, [VariableRef("Shafting", "load_torque")])


def test_all_problems_are_reported_at_once(models):
    bad = [
        Connection.parse("PenstockTurbine.tork", "Shafting.torque"),
        Connection.parse("Shafting.angular_acceleration", "PenstockTurbine.speed"),
    ]
    with pytest.raises(InvalidConnectionError) as exc:
        check_connections(models, bad)
    assert "tork" in str(exc.value) and "'1/s'" in str(exc.value)


def test_variable_ref_parse():
    assert VariableRef.parse("Shafting.x1") == VariableRef("Shafting", "x1")
    with pytest.raises(ValueError, match=r"Block\.variable"):
        VariableRef.parse("speed")


def test_real_model_descriptions(built_fmus):
    paths = built_fmus
    models = {n: read_model_info(p) for n, p in paths.items()}
    check_connections(models, unit_connections(), [VariableRef("Shafting", "load_torque")])
    # the real FMUs declare 'pu' on the exchanged signals: change one unit and it is caught
    pt = models["PenstockTurbine"]
    var = dataclasses.replace(pt.variables["speed"], unit="rad/s")
    models["PenstockTurbine"] = dataclasses.replace(pt, variables={**pt.variables, "speed": var})
    with pytest.raises(
        InvalidConnectionError,
        match=r"unit of Shafting\.speed is 'pu' but PenstockTurbine\.speed "
        r"expects 'rad/s'",
    ):
        check_connections(models, unit_connections())


def test_real_fmu_parameter_is_not_an_output(built_fmus):
    models = {n: read_model_info(p) for n, p in built_fmus.items()}
    with pytest.raises(InvalidConnectionError, match="causality 'parameter'"):
        check_connections(models, [Connection.parse("Shafting.T_ab", "GovernorServo.speed")])
