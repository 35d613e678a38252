"""The C kernel of the characteristic turbine (fmus/native/c/hc_suter.c, hc_characteristic.c)
held to the Python reference (fmus/physics/suter.py, suter_file.py, characteristic.py,
characteristic_blocks.py): the table read from its file, its interpolation, head, torque, the
rigid column's step, the turbine node and the rigid block are bit-identical, and a malformed
table is refused with the Python message."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from characteristic_support import FRANCIS_TABLE, data_line, replace_field, table_lines
from native_support import HcError, compile_kernel

from hydrocosim.fmus.physics import characteristic as ch
from hydrocosim.fmus.physics import suter_file
from hydrocosim.fmus.physics.characteristic_blocks import CharacteristicPenstockTurbineModel
from hydrocosim.fmus.physics.errors import ModelRangeError

D = ctypes.c_double
P = ctypes.POINTER(D)
V = ctypes.c_void_p
E = ctypes.POINTER(HcError)


class HcCharTurbine(ctypes.Structure):
    """The kernel's HcCharTurbine."""

    _fields_ = (
        ("T_w", D),
        ("per_unit", ctypes.c_int),
        ("flow", D),
        ("inlet_head", D),
        ("stepped", ctypes.c_int),
        ("mean_head", D),
    )


@pytest.fixture(scope="module")
def k(tmp_path_factory):
    lib = compile_kernel(tmp_path_factory.mktemp("kernel"))
    lib.hc_suter_read_file.argtypes = [ctypes.c_char_p, ctypes.POINTER(V), E]
    lib.hc_suter_parse.argtypes = [
        ctypes.c_char_p,
        ctypes.c_size_t,
        ctypes.c_char_p,
        ctypes.POINTER(V),
        E,
    ]
    lib.hc_suter_free.argtypes = [V]
    lib.hc_suter_values.argtypes = [V, D, D, ctypes.c_int, P]
    lib.hc_char_head_and_slope.argtypes = [V, D, D, D, P]
    lib.hc_char_torque.argtypes = [V, D, D, D]
    lib.hc_char_torque.restype = D
    lib.hc_char_column_step.argtypes = [V, D, D, D, D, D, D, P, E]
    lib.hc_char_turbine_node.argtypes = [V, D, D, D, D, D, D, D, P, E]
    lib.hc_char_turbine_init.argtypes = [ctypes.POINTER(HcCharTurbine), D, ctypes.c_int, E]
    lib.hc_char_turbine_outputs.argtypes = [ctypes.POINTER(HcCharTurbine), V, D, D, P]
    lib.hc_char_turbine_step.argtypes = [ctypes.POINTER(HcCharTurbine), V, D, D, D, D, D, E]
    return lib


@pytest.fixture(scope="module")
def tables(k):
    """(the kernel's table, the Python table) of the shipped Francis table."""
    pointer, err = V(), HcError()
    assert (
        k.hc_suter_read_file(str(FRANCIS_TABLE).encode(), ctypes.byref(pointer), ctypes.byref(err))
        == 0
    ), err.message
    yield pointer, suter_file.read_table(FRANCIS_TABLE)
    k.hc_suter_free(pointer)


def test_interpolation_head_and_torque_are_bit_identical(k, tables):
    c, py = tables
    rng = np.random.default_rng(5)
    out, hs = (D * 4)(), (D * 2)()
    for x, y in rng.uniform([0.0, 0.02], [2 * math.pi, 1.6], size=(3000, 2)):
        k.hc_suter_values(c, x, y, 0, out)
        assert tuple(out) == py.values(x, y)
        k.hc_suter_values(c, x, y, 1, out)
        assert (out[0], out[2]) == py.values(x, y)[::2]
    for q, n, y in rng.uniform([-1.5, -1.5, -0.01], [1.5, 2.5, 1.3], size=(3000, 3)):
        assert k.hc_char_torque(c, q, n, y) == ch.characteristic_torque(py, q, n, y)
        if y > 0.0:
            k.hc_char_head_and_slope(c, q, n, y, hs)
            assert tuple(hs) == ch.head_and_slope(py, q, n, y)


def test_column_step_and_turbine_node_are_bit_identical(k, tables):
    c, py = tables
    rng = np.random.default_rng(6)
    q_new, node, err = D(), (D * 2)(), HcError()
    for q, n, y, cp in rng.uniform(
        [-1.5, -1.5, -0.005, 30.0], [1.5, 2.5, 1.3, 900.0], size=(1500, 4)
    ):
        try:
            ref = ch.column_step(py, q, n, y, 1.0, 2.0, 0.005)
        except ModelRangeError:
            ref = None
        code = k.hc_char_column_step(
            c, q, n, y, 1.0, 2.0, 0.005, ctypes.byref(q_new), ctypes.byref(err)
        )
        assert (code == 0 and q_new.value == ref) or (code == 1 and ref is None)
        ref_node = ch.turbine_node(py, cp, 17.3, n, y, 60.0, 27.7, q)
        assert (
            k.hc_char_turbine_node(c, cp, 17.3, n, y, 60.0, 27.7, q, node, ctypes.byref(err)) == 0
        )
        assert tuple(node) == ref_node


@pytest.mark.parametrize("formulation", ["deviation", "per-unit"])
def test_rigid_block_is_bit_identical_through_a_closure(k, tables, formulation):
    """A closure to zero and on, with the speed rising and then reversing: every output and
    the flow after every step equal."""
    c, py = tables
    pu = formulation == "per-unit"
    shift = 0.0 if pu else -1.0
    block = CharacteristicPenstockTurbineModel(py, 2.0, formulation)
    m, err = HcCharTurbine(), HcError()
    assert k.hc_char_turbine_init(ctypes.byref(m), 2.0, int(pu), ctypes.byref(err)) == 0
    out = (D * 3)()
    for i in range(1200):
        t = 0.01 * i
        speed = 1.0 + 0.5 * math.sin(0.4 * t) - 0.2 * t + shift
        opening = max(1.0 - t / 9.0, 0.0) + shift
        inlet = 1.0 + 0.05 * math.sin(0.7 * t)  # a plant's Waterway head at the inlet
        k.hc_char_turbine_outputs(ctypes.byref(m), c, speed, opening, out)
        assert tuple(out) == block.outputs(speed, opening)
        assert (
            k.hc_char_turbine_step(
                ctypes.byref(m), c, speed, opening, 0.01, 0.005, inlet, ctypes.byref(err)
            )
            == 0
        )
        block.step(speed, opening, 0.01, 0.005, inlet)
        assert m.flow == block.flow


def refusal(k, text: str) -> tuple[str, str]:
    """(the kernel's message, Python's) for a table text."""
    pointer, err = V(), HcError()
    data = text.encode()
    code = k.hc_suter_parse(data, len(data), b"t.csv", ctypes.byref(pointer), ctypes.byref(err))
    with pytest.raises(suter_file.CharacteristicTableError) as info:
        suter_file.parse_table(text, "t.csv")
    assert code == 2 and not pointer.value
    return err.message.decode(), str(info.value)


def test_malformed_tables_are_refused_with_the_python_message(k):
    lines = table_lines()
    i = data_line(lines, 0, 3)
    cases = [
        replace_field(lines, i, 3, "nan"),
        replace_field(lines, i, 0, "inf"),
        replace_field(lines, i, 1, "abc"),
        replace_field(lines, i, 2, ""),
        replace_field(lines, i, 3, "1,2"),
        replace_field(lines, i, 0, "-0.8"),
        [lines[0], *lines[26:51], *lines[1:26], *lines[51:]],  # non-monotone openings
        lines[: data_line(lines, 1, 5)] + lines[data_line(lines, 1, 6) :],  # a gap in x
        lines[:-3],  # the last block short of 2 pi
        lines[:26],  # one opening
        replace_field(lines, data_line(lines, 1, 0), 1, "0.1"),  # a block not starting at 0
        replace_field(lines, data_line(lines, 2, 4), 1, "1.0"),  # another grid
        replace_field(lines, data_line(lines, 1, 24), 2, "7.0"),  # not periodic
        replace_field(lines, data_line(lines, 1, 4), 1, "0.5"),  # x not increasing
        ["opening,x,WH", *lines[1:]],
        ["# no data"],
    ]
    for case in cases:
        ours, python = refusal(k, "\n".join(case) + "\n")
        assert ours == python
    # the rated point: openings that do not reach 1, and a table not per-unit of its rated point
    below = [lines[0], *(ln for ln in lines[1:] if ln.startswith(("0.8,",)))]
    below += [ln.replace("1.2,", "0.9,", 1) for ln in lines[1:] if ln.startswith("1.2,")]
    ours, python = refusal(k, "\n".join(below) + "\n")
    assert ours == python and "rated point" in ours
    scaled = [lines[0]] + [
        ",".join([*ln.split(",")[:3], repr(0.9 * float(ln.split(",")[3]))]) for ln in lines[1:]
    ]
    ours, python = refusal(k, "\n".join(scaled) + "\n")
    assert ours == python and "column WB" in ours
