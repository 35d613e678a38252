"""Every parameter has a physical
range, checked with exit 2 before any FMU starts, naming where the value came from; the FMU
shells refuse a value outside it set by another host."""

from __future__ import annotations

import functools
import math

import pytest
from orchestrator_mocks import MOCK_PATHS, mock_factory
from reliability_support import CLOSURE, LOAD_STEP, write

import hydrocosim
from hydrocosim import api, cli
from hydrocosim.errors import ScenarioError
from hydrocosim.fmus.physics.parameters import catalogue, parameter_set_names, parameter_values
from hydrocosim.unit.runner import run_scenario

POSITIVE = ("T_w", "T_ab", "T_y", "M_gB", "omega_r", "k1", "k2", "m1", "m2", "delta", "delta0")
POSITIVE += ("mu0", "R", "L", "h_oil", "R_b", "L_b", "c_s", "l")
MAY_BE_ZERO = ("e_n", "k_p", "k_i", "k_d", "e1", "e2", "c", "k_r", "f", "k_j", "I_j", "mu")
MAY_BE_ZERO += ("K_h", "B0", "C_y", "C_x", "k_w", "K0", "D0", "m_f", "tau0", "n_seal", "b_seal")
MAY_BE_ZERO += ("d",)


def test_every_catalogue_parameter_has_a_physical_range():
    from hydrocosim.fmus.physics.parameters import check_value, fmu_parameters

    for name, p in catalogue().items():
        assert p.min is not None and p.max is not None, f"{name} has no range"
        assert p.min < p.max, name
        assert check_value(name, p.value) is None, f"{name}: its default is outside its range"
    for name in POSITIVE:
        p = catalogue()[name]
        assert p.min == 0.0 and p.min_exclusive, name
        assert check_value(name, 0.0) is not None and check_value(name, -1.0) is not None
    for name in MAY_BE_ZERO:
        assert check_value(name, 0.0) is None, name
    sub = fmu_parameters()["substep"]
    assert sub.min == 0.0 and sub.min_exclusive and check_value("substep", 0.005) is None


@pytest.mark.parametrize("parameter_set", parameter_set_names())
def test_every_bundled_parameter_set_lies_in_the_ranges(parameter_set):
    from hydrocosim.fmus.physics.parameters import check_value

    for name, value in parameter_values(parameter_set).items():
        assert check_value(name, value) is None, (parameter_set, name, value)


@pytest.mark.parametrize(
    ("name", "value", "expected"),
    [
        ("m1", 0.0, "expected a number in (0, 1e+08] kg, got 0"),
        ("m1", -1000.0, "expected a number in (0, 1e+08] kg, got -1000"),
        ("T_w", 1e308, "expected a number in (0, 100] s, got 1e+308"),
        ("T_w", math.nan, "NaN is not a number this field takes; expected a number in (0, 100] s"),
        ("T_w", math.inf, "inf is not a number this field takes"),
        ("substep", -1.0, "expected a number in (0, 1] s, got -1"),
        ("delta0", 0.0, "expected a number in (0, 0.1] m, got 0"),
    ],
)
def test_values_outside_the_ranges_are_refused(name, value, expected):
    from hydrocosim.fmus.physics.parameters import check_value

    assert expected in check_value(name, value)


def _recording(monkeypatch):
    made: list[str] = []
    factory = mock_factory()

    def recording(name, path):
        sim = factory(name, path)
        setup = sim.setup

        def recorded(*args, **kwargs):
            made.append(name)
            return setup(*args, **kwargs)

        sim.setup = recorded
        return sim

    monkeypatch.setattr(
        api,
        "run_scenario",
        functools.partial(run_scenario, fmu_paths=MOCK_PATHS, factory=recording),
    )
    return made


@pytest.mark.parametrize(
    ("setting", "expected"),
    [
        ("m1=0", "command line: --set m1: expected a number in (0, 1e+08] kg, got 0"),
        ("m1=-1000", "command line: --set m1: expected a number in (0, 1e+08] kg, got -1000"),
        ("T_w=1e308", "command line: --set T_w: expected a number in (0, 100] s, got 1e+308"),
        ("substep=-1", "command line: --set substep: expected a number in (0, 1] s, got -1"),
        (
            "substep=0.02",
            "command line: --set substep: expected a substep no longer than coupling.step = "
            "0.01 s, got 0.02 s",
        ),
        (
            "T_w=nan",
            "command line: --set T_w: NaN is not a number this field takes; expected a number "
            "in (0, 100] s",
        ),
        ("delta0=0", "command line: --set delta0: expected a number in (0, 0.1] m, got 0"),
    ],
)
def test_set_outside_a_range_exits_2_naming_the_command_line(
    tmp_path, monkeypatch, capsys, setting, expected
):
    made = _recording(monkeypatch)
    path = write(tmp_path, LOAD_STEP)
    out = tmp_path / "out"
    args = ["run", str(path), "--out", str(out), "--no-progress", "--no-plots"]
    assert cli.main(args) == 0  # a complete result first (it must survive)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    made.clear()
    assert cli.main([*args, "--set", setting]) == 2
    err = capsys.readouterr().err
    assert err == f"hydrocosim: error: {expected}\n"
    assert str(path) not in err  # the file is not blamed for a command-line value
    assert made == []  # before any FMU started
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_file_value_outside_its_range_names_the_file_and_the_field(tmp_path):
    path = write(tmp_path, CLOSURE + "\n[parameters]\nm2 = -1.0\nsubstep = 0.001\n")
    with pytest.raises(ScenarioError) as exc:
        run_scenario(path, write=False, fmu_paths=MOCK_PATHS, factory=mock_factory())
    assert str(exc.value) == f"{path}: parameters.m2: expected a number in (0, 1e+08] kg, got -1"
    assert exc.value.exit_code == 2


def test_an_api_keyword_outside_its_range_names_the_keyword(tmp_path):
    path = write(tmp_path, CLOSURE)
    with pytest.raises(ScenarioError) as exc:
        hydrocosim.run(path, T_w=1e308, fmu_paths=MOCK_PATHS)
    assert str(exc.value) == "keyword argument: T_w: expected a number in (0, 100] s, got 1e+308"
    with pytest.raises(ScenarioError) as exc:
        hydrocosim.run(path, overrides={"parameters.c_s": 0.0}, fmu_paths=MOCK_PATHS)
    assert str(exc.value).startswith("overrides: parameters.c_s: expected a number in (0, 0.1]")
    with pytest.raises(ScenarioError) as exc:  # a scenario built in code
        hydrocosim.Scenario.closure_law([(0, 1), (10, 0)], parameters={"k1": 0.0})
    assert str(exc.value).startswith("<scenario>: parameters.k1: expected a number in (0, 1e+12]")


def test_an_unknown_set_parameter_names_the_command_line(tmp_path, monkeypatch, capsys):
    _recording(monkeypatch)
    path = write(tmp_path, CLOSURE)
    assert cli.main(["run", str(path), "--set", "nonsense=1", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hydrocosim: error: command line: --set nonsense: expected a parameter")


# -- the FMUs themselves, set by another host ------------------------------------------------
def test_the_shells_refuse_values_outside_the_ranges():
    from hydrocosim.fmus.interface import parameter_problem

    assert parameter_problem("mode", 3) == "expected one of 1 (pid), 2 (law), got 3"
    assert parameter_problem("formulation", 2) is None
    assert parameter_problem("closure_law_points", 65) == "expected a number in [1, 64], got 65"
    assert parameter_problem("closure_law_opening[3]", 1.5) == (
        "expected a number in [0, 1], got 1.5"
    )
    assert parameter_problem("closure_law_time", 4.0) is None
    assert parameter_problem("m1", -1.0).startswith("expected a number in (0, 1e+08] kg")
    assert parameter_problem("start_on_rated_orbit", True) is None


@pytest.mark.parametrize(
    ("block", "name", "value", "setter"),
    [
        ("Shafting", "m1", -1000.0, "setReal"),
        ("Shafting", "delta0", 0.0, "setReal"),
        ("PenstockTurbine", "T_w", 1e308, "setReal"),
        ("GovernorServo", "substep", -1.0, "setReal"),
        ("GovernorServo", "mode", 3, "setInteger"),
        ("GovernorServo", "closure_law_points", 0, "setInteger"),
        ("GovernorServo", "closure_law_points", 65, "setInteger"),  # beyond the arrays
        ("GovernorServo", "closure_law_opening[2]", -0.5, "setReal"),
    ],
)
def test_an_fmu_refuses_an_out_of_range_value_from_another_host(
    built_fmus, tmp_path, block, name, value, setter
):
    """fmpy as the other host: the set call fails with an error status and the FMU's log says
    why; the host goes on (a new instance with good values runs)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    path = str(built_fmus[block])
    md = read_model_description(path)
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    logged: list[str] = []

    def open_instance(folder):
        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

        callbacks = fmi2CallbackFunctions()

        def log(env, instance, status, category, message):
            logged.append(message.decode())

        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=extract(path, unzipdir=str(tmp_path / folder)),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="other-host",
        )
        fmu.instantiate(callbacks=callbacks, loggingOn=True)
        fmu.setupExperiment(startTime=0.0)
        return fmu, callbacks

    fmu, _cb = open_instance("refusing")
    with pytest.raises(FMICallException) as exc:
        getattr(fmu, setter)([vrs[name]], [value])
    assert exc.value.status >= 3  # error or fatal: never OK, never a crash
    assert any(f"parameter {name} = {value!r} refused" in m for m in logged), logged
    good, _cb2 = open_instance("good")
    good.enterInitializationMode()
    good.exitInitializationMode()
    good.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    good.terminate()
    good.freeInstance()
