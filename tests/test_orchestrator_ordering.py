"""The transfer order from the FMUs' declared direct feedthrough (hydrocosim.cosim.ordering):
what every FMU hydrocosim builds declares, the unit's order derived from it, and the refusal
of an algebraic loop naming the cycle."""

from __future__ import annotations

from pathlib import Path

import pytest
from orchestrator_mocks import MOCK_PATHS, make_model, mock_factory

from hydrocosim.cosim import AlgebraicLoopError, Connection, output_dependencies, transfer_order
from hydrocosim.cosim.model import read_model_info
from hydrocosim.errors import EXIT_BAD_INPUT, InvalidConnectionError
from hydrocosim.fmus.interface import FEEDTHROUGH, OUTPUTS
from hydrocosim.unit.interface import BLOCKS, unit_connections
from hydrocosim.unit.runner import build_execution, run_scenario
from hydrocosim.unit.scenario import resolve_scenario

LOAD = Path(__file__).parents[1] / "scenarios/load/decrease-5.toml"
"""Gauss-Seidel with extrapolation: the order changes the numbers."""
UNIT_ORDER = ["PenstockTurbine", "Shafting", "GovernorServo"]
"""docs/model.md, Causality: states -> torque (A) -> angular acceleration (C) -> governor (B)."""


def test_the_interface_declares_every_output_of_every_model():
    for model, outputs in OUTPUTS.items():
        assert sorted(FEEDTHROUGH[model]) == sorted(name for name, _, _ in outputs), model


@pytest.mark.parametrize("kinds", ["built_fmus", "built_fmus3", "native_fmus", "native_fmus3"])
def test_every_fmu_we_build_declares_its_outputs_dependencies(kinds, request):
    fmus = request.getfixturevalue(kinds)
    models = {name: read_model_info(path) for name, path in fmus.items()}
    for name, model in models.items():
        declared = model.dependencies
        assert set(declared) == set(model.names("output")), name
        assert {k: tuple(v or ()) for k, v in declared.items()} == FEEDTHROUGH[name], name
    unit = {b: models[b] for b in BLOCKS}
    assert transfer_order(unit, unit_connections(), BLOCKS) == UNIT_ORDER
    # the elastic penstock in the PenstockTurbine slot: its flow is direct feedthrough too
    unit["PenstockTurbine"] = models["ElasticPenstockTurbine"]
    assert transfer_order(unit, unit_connections(), BLOCKS) == UNIT_ORDER


def test_the_pythonfmu_load_schedule_declares_its_output_a_state():
    from hydrocosim.fmus.build import ensure_load_schedule

    assert read_model_info(ensure_load_schedule()).dependencies == {"load_torque": ()}


def _model(name, inputs, outputs, feedthrough=None):
    return make_model(
        name, dict.fromkeys(inputs, "1"), dict.fromkeys(outputs, "1"), {}, feedthrough
    )


def _links(*pairs):
    return [Connection.parse(a, b) for a, b in pairs]


def test_an_output_without_declared_dependencies_depends_on_every_input():
    model = _model("A", ["u", "v"], ["y", "z"], {"y": ()})
    assert output_dependencies(model) == {"y": (), "z": ("u", "v")}


def test_blocks_free_to_go_keep_the_listed_order_and_states_constrain_nothing():
    models = {
        "A": _model("A", ["u"], ["y"], {"y": ()}),
        "B": _model("B", ["u"], ["y"], {"y": ()}),
        "C": _model("C", ["u"], ["y"], {"y": ("u",)}),
    }
    links = _links(("A.y", "B.u"), ("B.y", "C.u"), ("C.y", "A.u"))
    # C's output is direct feedthrough: C before A; A and B are free
    assert transfer_order(models, links) == ["B", "C", "A"]
    assert transfer_order(models, links, ["C", "B", "A"]) == ["C", "B", "A"]
    assert transfer_order(models, links, ["A", "C", "B"]) == ["C", "A", "B"]


def test_an_algebraic_loop_is_refused_naming_the_cycle():
    models = {
        "Plant": _model("Plant", ["u"], ["y"], {"y": ("u",)}),
        "Control": _model("Control", ["e"], ["u"]),  # declares nothing: u depends on e
    }
    links = _links(("Plant.y", "Control.e"), ("Control.u", "Plant.u"))
    with pytest.raises(AlgebraicLoopError) as info:
        transfer_order(models, links)
    message = str(info.value)
    assert message.startswith(
        "algebraic loop between the FMUs: Plant.y -> Control.e -> Control.u -> Plant.u -> Plant.y"
    )
    assert "declares no dependencies" in message
    assert isinstance(info.value, InvalidConnectionError)
    assert info.value.exit_code == EXIT_BAD_INPUT
    # declared as a state, the loop is gone
    models["Control"] = _model("Control", ["e"], ["u"], {"u": ()})
    assert transfer_order(models, links) == ["Plant", "Control"]


def test_blocks_that_feed_each_other_without_a_loop_of_variables_are_refused():
    models = {
        "A": _model("A", ["a1", "a2"], ["y1", "y2"], {"y1": ("a1",), "y2": ()}),
        "B": _model("B", ["b1", "b2"], ["z1", "z2"], {"z1": ("b1",), "z2": ()}),
    }
    # A.y1 (from a1, fed by B.z2: a state) -> B.b2; B.z1 (from b1, fed by A.y2) -> A.a2
    links = _links(("A.y1", "B.b2"), ("B.z1", "A.a2"), ("B.z2", "A.a1"), ("A.y2", "B.b1"))
    with pytest.raises(AlgebraicLoopError, match=r"no transfer order of the blocks A, B: .*A\.y1"):
        transfer_order(models, links)


def test_the_unit_runner_derives_the_order_and_gives_the_same_results():
    scenario, _ = resolve_scenario(LOAD, {"scenario.end_time": 0.5})
    assert scenario.coupling.order is None
    execution = build_execution(scenario, LOAD, MOCK_PATHS, factory=mock_factory())
    assert execution.algorithm.order == tuple(UNIT_ORDER)
    runs = [
        run_scenario(
            LOAD,
            {"scenario.end_time": 0.5, **given},
            write=False,
            fmu_paths=MOCK_PATHS,
            factory=mock_factory(),
        ).frame
        for given in ({}, {"coupling.order": UNIT_ORDER})
    ]
    assert runs[0].equals(runs[1])
