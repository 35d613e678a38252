"""The FMUs with the characteristic turbine (PenstockTurbine and ElasticPenstockTurbine built
with the Francis table of fit5 in their resources): driven alone through reverse flow and
reverse speed they give finite outputs, continuous across the quadrant boundaries; the native
FMU equals the pythonfmu one to 1e-12 and runs in the C host with an empty environment; they
pass fmpy's validation; an FMU without a table refuses the characteristic turbine."""

from __future__ import annotations

import numpy as np
import pytest
from characteristic_support import FRANCIS_TABLE
from fmpy.validation import validate_fmu
from native_support import Protocol, run_fmpy, run_host

from hydrocosim.fmus.build import ensure_characteristic_fmus
from hydrocosim.fmus.native.build import ensure_characteristic_native_fmus
from hydrocosim.fmus.physics import suter_file
from hydrocosim.unit.characteristic import RESOURCE_COMMENT

pytestmark = pytest.mark.extra("interop")  # the FMUs are built for FMI 3.0 too (pythonfmu3)

MODELS = ("PenstockTurbine", "ElasticPenstockTurbine")
OUTPUTS = ["torque", "flow", "head"]


@pytest.fixture(scope="module")
def table_text() -> str:
    return suter_file.table_text(suter_file.read_table(FRANCIS_TABLE), [RESOURCE_COMMENT])


@pytest.fixture(scope="module")
def fmus(tmp_path_factory, table_text):
    """{(kind, fmi): {model: path}} of the FMUs with the table."""
    out = {}
    for fmi in (2, 3):
        folder = tmp_path_factory.mktemp(f"characteristic{fmi}")
        out["pythonfmu", fmi] = ensure_characteristic_fmus(table_text, fmi, folder / "py")
        out["native", fmi] = ensure_characteristic_native_fmus(
            table_text, fmi, folder / "native", windows=False
        )
    return out


def drive(stop: float = 12.0, every: float = 0.05) -> list[tuple[str, float, float]]:
    """Inputs through the four quadrants: the speed up to 3.3 at a part opening (the runner
    pumps: reverse flow), down through zero to -1.5 (reverse speed, braking), the vanes
    opening fully, then closing at reverse speed."""
    out = []
    for t in np.arange(0.0, stop + 1e-9, every):
        if t < 3.0:
            speed, opening = 1.0 + 2.3 * t / 3.0, 0.3
        elif t < 6.0:
            speed, opening = 3.3 - 4.8 * (t - 3.0) / 3.0, 0.3
        elif t < 8.0:
            speed, opening = -1.5, 0.3 + 0.7 * (t - 6.0) / 2.0
        else:
            speed, opening = -1.5, max(1.0 - (t - 8.0) / 3.0, 0.0)
        out += [("speed", float(t), float(speed)), ("opening", float(t), float(opening))]
    return out


def protocol() -> Protocol:
    return Protocol(
        12.0,
        0.01,
        booleans={"characteristic_turbine": True},
        integers={"formulation": 2},  # per-unit
        inputs=drive(),
        outputs=OUTPUTS,
    )


@pytest.mark.parametrize("model", MODELS)
def test_through_reverse_flow_and_reverse_speed_finite_and_continuous(fmus, model):
    rows = run_fmpy(fmus["pythonfmu", 2][model], protocol()).rows
    time, torque, flow, head = rows.T
    assert np.all(np.isfinite(rows))
    speed = np.interp(time, *zip(*[(t, v) for n, t, v in drive() if n == "speed"], strict=True))
    assert flow.min() < -0.05 and flow.max() > 0.5  # both flow directions
    assert speed.min() < -1.0  # reverse speed
    # across each quadrant boundary (a sign change of flow or speed) the outputs change no
    # more than at the other input changes around it (every 0.05 s)
    crossings = np.flatnonzero((flow[:-1] * flow[1:] < 0) | (speed[:-1] * speed[1:] < 0))
    assert len(crossings) >= 2
    for series in (torque, flow, head):
        steps = np.abs(np.diff(series))
        for i in crossings:
            around = np.delete(steps[max(i - 25, 0) : i + 26], min(i, 25))
            assert steps[i] <= 2.0 * around.max() + 1e-3, (model, i)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", MODELS)
def test_native_equals_pythonfmu_and_runs_in_the_c_host(fmus, native_host, model, fmi, tmp_path):
    p = protocol()
    ref = run_fmpy(fmus["pythonfmu", fmi][model], p)
    assert ref.failure is None
    native = run_fmpy(fmus["native", fmi][model], p)
    assert native.failure is None
    assert np.abs(native.rows - ref.rows).max() <= 1e-12
    host = run_host(native_host, fmus["native", fmi][model], p, tmp_path)  # env = {}
    assert host.returncode == 0 and host.fails == [], (host.fails, host.logs)
    assert np.abs(host.rows - ref.rows).max() <= 1e-12


@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_fmpy_validates_the_fmus_with_a_table(fmus, kind):
    for fmi in (2, 3):
        for path in fmus[kind, fmi].values():
            assert validate_fmu(str(path)) == []


def pythonfmu_refusal(path, booleans, tmp_path) -> list[str]:
    """Set the Booleans in the pythonfmu FMU with fmpy and enter initialisation: the call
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
        instanceName="no-table",
    )
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    for name, value in booleans.items():
        fmu.setBoolean([vrs[name]], [value])
    with pytest.raises(FMICallException) as exc:
        fmu.enterInitializationMode()
    assert exc.value.status >= 3
    return logged


@pytest.mark.parametrize("model", MODELS)
def test_an_fmu_without_a_table_refuses_the_characteristic(
    native_host, native_fmus, built_fmus, model, tmp_path
):
    booleans = {"characteristic_turbine": True}
    expected = (
        f"{model}: characteristic_turbine = true needs the table resources/characteristic.csv"
    )
    run = run_host(
        native_host, native_fmus[model], Protocol(0.1, 0.01, booleans=booleans), tmp_path
    )
    assert run.returncode == 3 and run.fails == ["fmi2EnterInitializationMode 3"]
    assert any(expected in log for log in run.logs), run.logs
    logged = pythonfmu_refusal(built_fmus[model], booleans, tmp_path)
    assert any(expected in log for log in logged), logged
