"""The native Waterway: its kernel (fmus/native/c/hc_waterway.c) against the Python reference
bit for bit, and the native FMUs of a plant against the pythonfmu ones (docs/plant.md)."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from native_support import HcError, HcWaterway, compile_kernel

from hydrocosim.fmus import interface
from hydrocosim.fmus.interface import FORMULATION
from hydrocosim.fmus.physics import surge_tank
from hydrocosim.fmus.physics.parameters import parameter_values
from hydrocosim.fmus.physics.waterway import PARAMETER_NAMES, WaterwayModel, WaterwayParameters

D = ctypes.c_double
FIT5 = {n: parameter_values("fit5")[n] for n in PARAMETER_NAMES}
FLOWS = D * 8
KINDS = {
    "rigid-tank": (True, False, 0.0),
    "rigid-throttled": (True, False, 1.7e-3),
    "elastic-tank": (True, True, 1.7e-3),
    "elastic-open": (False, True, 0.0),
}


@pytest.fixture(scope="module")
def k(tmp_path_factory):
    lib = compile_kernel(tmp_path_factory.mktemp("kernel"))
    lib.hc_waterway_parameter_names.restype = ctypes.c_char_p
    lib.hc_waterway_size.restype = ctypes.c_size_t
    lib.hc_waterway_outflow.restype = D
    return lib


def c_init(k, values, outlets=1.0, tank=True, elastic=False, formulation="per-unit", start=0.0):
    m, err = HcWaterway(), HcError()
    code = k.hc_waterway_init(
        ctypes.byref(m),
        (D * len(PARAMETER_NAMES))(*(float(values[n]) for n in PARAMETER_NAMES)),
        D(outlets),
        int(tank),
        int(elastic),
        FORMULATION.value(formulation),
        D(start),
        ctypes.byref(err),
    )
    return code, err.message.decode(), m


def python_init(values, outlets=1.0, tank=True, elastic=False, formulation="per-unit", start=0.0):
    try:
        params = WaterwayParameters.from_mapping(values, outlets, tank, elastic)
        return None, WaterwayModel(params, formulation, start)
    except ValueError as exc:
        return str(exc), None


def test_kernel_takes_the_catalogue_parameters_in_their_order(k):
    names = k.hc_waterway_parameter_names().decode().split()
    assert names == interface.parameter_names("Waterway") == list(PARAMETER_NAMES)
    assert k.hc_waterway_size() == ctypes.sizeof(HcWaterway)


@pytest.mark.parametrize(
    ("change", "outlets", "tank", "elastic", "formulation"),
    [
        ({"N_t": 2.5}, 1.0, True, False, "per-unit"),
        ({}, 0.0, True, False, "per-unit"),
        ({}, 9.0, True, False, "per-unit"),
        ({}, 2.5, True, False, "per-unit"),
        ({"H_r": 0.0}, 1.0, True, False, "per-unit"),
        ({"Q_r": math.nan}, 1.0, True, False, "per-unit"),
        ({"L_t": -1.0}, 1.0, True, False, "per-unit"),
        ({"D_t": 0.0}, 1.0, True, False, "per-unit"),
        ({"f_t": -0.1}, 1.0, True, False, "per-unit"),
        ({"a_t": 0.0}, 1.0, True, True, "per-unit"),
        ({}, 1.0, False, False, "per-unit"),
        ({"A_s": 0.0}, 1.0, True, False, "per-unit"),
        ({"k_s": -1.0}, 1.0, True, False, "per-unit"),
        ({"z_max": 59.0}, 1.0, True, False, "per-unit"),
        ({"z_min": 61.0}, 1.0, True, False, "per-unit"),
    ],
)
def test_refused_parameters_have_the_python_messages(
    k, change, outlets, tank, elastic, formulation
):
    values = {**FIT5, **change}
    message, _ = python_init(values, outlets, tank, elastic, formulation)
    assert message is not None
    code, c_message, _ = c_init(k, values, outlets, tank, elastic, formulation)
    assert (code, c_message) == (2, message)


def assert_same(m: HcWaterway, ref: WaterwayModel) -> None:
    names = ("tunnel_flow", "level", "tank_flow", "junction_head")
    assert [getattr(m.tank, n) for n in names] == [getattr(ref.tank, n) for n in names]
    assert m.time == ref.time
    if ref.params.elastic_tunnel:
        n = ref.params.N_t
        assert list(m.H[: n + 1]) == ref.H.tolist() and list(m.Q[: n + 1]) == ref.Q.tolist()
        assert (m.c_plus, m.level_index) == (ref.c_plus, ref.level_index)


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
def test_model_walk_is_bit_identical(k, kind, formulation):
    """Random flows of three outlets (a fourth input ignored), communication steps that are
    and are not multiples of the elastic tunnel's MOC step, outputs read between steps: the
    tunnel, the tank and the outputs agree exactly."""
    tank, elastic, ks = KINDS[kind]
    values = {**FIT5, "k_s": ks, "N_t": 30.0}
    code, _, m = c_init(k, values, 3.0, tank, elastic, formulation, start=0.5)
    _, ref = python_init(values, 3.0, tank, elastic, formulation, start=0.5)
    assert code == 0
    assert_same(m, ref)
    rated = 1.0 if formulation == "per-unit" else 0.0
    rng = np.random.default_rng(5)
    flows = [rated] * 8
    t, out, err = 0.5, (D * 5)(), HcError()
    for _ in range(300):
        flows = [float(f + rng.normal(0.0, 0.05)) for f in flows]
        c_flows = FLOWS(*flows)
        k.hc_waterway_outputs(ctypes.byref(m), c_flows, out)
        expected = ref.outputs(flows)
        assert tuple(out) == (
            expected.manifold_head,
            expected.tank_level,
            expected.tunnel_flow,
            expected.tank_flow,
            expected.outflow,
        )
        h = float(rng.choice([0.01, 0.004, 0.0125, 0.1]))
        ref.time = m.time = t
        ref.step(flows, h, 0.005)
        assert k.hc_waterway_step(ctypes.byref(m), c_flows, D(h), D(0.005), ctypes.byref(err)) == 0
        t = t + h
        assert_same(m, ref)
    assert abs(ref.tank.level - 60.0) > 1e-3 or not tank  # the walk moved the tank


def test_level_limit_stops_where_python_does(k):
    values = {**FIT5, "A_s": 20.0, "z_max": 63.0}
    _, ref = python_init(values)
    code, _, m = c_init(k, values)
    assert code == 0
    err, zero = HcError(), FLOWS(*[0.0] * 8)
    t = 0.0
    for _ in range(5000):
        ref.time = m.time = t
        c_code = k.hc_waterway_step(ctypes.byref(m), zero, D(0.01), D(0.005), ctypes.byref(err))
        try:
            ref.step([0.0] * 8, 0.01, 0.005)
        except surge_tank.SurgeTankLevelError as exc:
            assert c_code == 1 and err.message.decode() == str(exc)
            assert_same(m, ref)
            break
        assert c_code == 0
        t = t + 0.01
    else:
        pytest.fail("the level never left the tank")
