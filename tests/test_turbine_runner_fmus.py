"""The runner's coefficients of Eq. 2 as FMU parameters: the native FMUs (C host, empty
environment) give the pythonfmu FMUs' outputs (fmpy) to 1e-12 for a runner other than the
paper's, FMI 2.0 and 3.0, rigid and elastic; both kinds refuse coefficients that make the
turbine singular or unsteady with the same one-line message naming the parameter."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from native_support import OTHER_RUNNER, Protocol, run_fmpy, run_host

from hydrocosim.fmus.interface import FORMULATION
from hydrocosim.fmus.physics.turbine import SurfaceCluster

OUTPUTS = ["torque", "flow", "head"]


@pytest.fixture(scope="module")
def kinds(native_fmus, native_fmus3, built_fmus, built_fmus3):
    return {2: (native_fmus, built_fmus), 3: (native_fmus3, built_fmus3)}


def closure(runner: SurfaceCluster) -> Protocol:
    """Per-unit, the opening closed from 1 to 0.2 in 1.6 s through both region limits of the
    other runner (0.8, 0.5), the speed rising as in a load rejection."""
    law = [("opening", 0.1 + 0.05 * i, 1.0 - 0.025 * (i + 1)) for i in range(32)]
    speeds = [("speed", 0.1 + 0.1 * i, 1.0 + 0.02 * (i + 1)) for i in range(18)]
    return Protocol(
        2.0,
        0.01,
        reals={"T_w": 2.0, **runner.as_dict()},
        integers={"formulation": FORMULATION.value("per-unit")},
        inputs=[("opening", 0.0, 1.0), ("speed", 0.0, 1.0), *law, *speeds],
        outputs=OUTPUTS,
    )


@pytest.mark.parametrize("model", ["PenstockTurbine", "ElasticPenstockTurbine"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_native_equals_pythonfmu_for_another_runner(native_host, kinds, fmi, model, tmp_path):
    native, python = kinds[fmi]
    runs = {}
    for name, runner in (("other", OTHER_RUNNER), ("paper", SurfaceCluster.paper())):
        protocol = closure(runner)
        run = run_host(native_host, native[model], protocol, tmp_path)
        assert run.returncode == 0 and run.fails == [], (run.fails, run.logs)
        ref = run_fmpy(python[model], protocol)
        assert ref.failure is None
        assert run.rows.shape == ref.rows.shape == (201, 4)
        scale = np.maximum(np.abs(ref.rows[:, 1:]).max(axis=0), 1.0)
        err = np.abs(run.rows[:, 1:] - ref.rows[:, 1:]).max(axis=0) / scale
        assert np.all(err <= 1e-12), dict(zip(OUTPUTS, err, strict=True))
        runs[name] = ref.rows
    # the coefficients reach the model: another runner, another transient
    assert np.abs(runs["other"][:, 1] - runs["paper"][:, 1]).max() > 0.05


REFUSED = [
    ({"y_b2": 0.5}, "deviation"),
    ({"e_qh0": 0.1, "e_qh1": -0.15}, "deviation"),
    ({"e_qy0": 1.7}, "per-unit"),
]


def _pythonfmu_refusal(path, reals, integers, tmp_path) -> list[str]:
    """Set the parameters in the pythonfmu FMU with fmpy and enter initialisation: the call
    must fail; the messages the FMU logged."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    md = read_model_description(str(path))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    logged: list[str] = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, i, s, c, m: logged.append(m.decode()))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(path), unzipdir=str(tmp_path / "pythonfmu")),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="other-host",
    )
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    for name, value in reals.items():
        fmu.setReal([vrs[name]], [value])
    for name, value in integers.items():
        fmu.setInteger([vrs[name]], [value])
    with pytest.raises(FMICallException) as exc:
        fmu.enterInitializationMode()
    assert exc.value.status >= 3
    return logged


@pytest.mark.parametrize("model", ["PenstockTurbine", "ElasticPenstockTurbine"])
@pytest.mark.parametrize(("change", "formulation"), REFUSED)
def test_both_kinds_refuse_a_singular_runner_alike(
    native_host, native_fmus, built_fmus, model, change, formulation, tmp_path
):
    runner = dataclasses.replace(SurfaceCluster.paper(), **change)
    problem = runner.problem(formulation)
    assert problem is not None
    message = f"{model}: {problem}"
    assert message.count("\n") == 0 and problem.parameter in message
    integers = {"formulation": FORMULATION.value(formulation)}
    protocol = Protocol(0.1, 0.01, reals=change, integers=integers, outputs=OUTPUTS)
    run = run_host(native_host, native_fmus[model], protocol, tmp_path)
    assert run.returncode == 3 and run.fails == ["fmi2EnterInitializationMode 3"]
    assert any(log == f"3 logStatusError: {message}" for log in run.logs), run.logs
    logged = _pythonfmu_refusal(built_fmus[model], change, integers, tmp_path)
    assert any(message in log for log in logged), logged
