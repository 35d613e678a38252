"""The master is generic: two FMUs made for the purpose, coupled from an SSP file, match the
analytic solution with the expected order of the coupling scheme.

The classic two-mass oscillator is split into two pythonfmu FMUs (sources in
``tests/two_mass/``, built here into a temporary folder): ``WallMass``, mass 1 on a spring to the
wall, driven by the coupling force ``F``; and ``CoupledMass``, mass 2 with the coupling
spring-damper, which takes mass 1's position and velocity and returns ``F`` (a force/displacement
coupling, ``F`` a direct-feedthrough output). The package is written with
:mod:`hydrocosim.interop.ssp` and run through :mod:`hydrocosim.cosim`; nothing of the hydropower
unit is involved. The reference is the modal solution of the coupled 2-DOF system.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
import scipy.linalg

import hydrocosim.cosim
from hydrocosim.cosim import Connection, make_algorithm
from hydrocosim.errors import ModelError
from hydrocosim.interop.run import run_ssp, ssp_execution
from hydrocosim.interop.ssp import (
    SSD_FILE,
    SspComponent,
    SspSystem,
    extract_fmus,
    read_ssp,
    ssd_xml,
    ssp_temp_dir,
    write_ssp,
)

SOURCES = Path(__file__).with_name("two_mass")
M1, K1, M2, K2, KC, DC = 1.0, 40.0, 2.0, 0.0, 25.0, 0.5
"""Masses [kg], wall springs [N/m], coupling spring [N/m] and damper [N s/m]."""
START = (0.01, 0.0, -0.02, 0.1)
"""x1 [m], v1 [m/s], x2 [m], v2 [m/s] at t = 0."""
END = 2.0
STEPS = (0.02, 0.01, 0.005)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[str, Path]:
    """The two FMUs, built with pythonfmu's command line into a temporary folder."""
    folder = tmp_path_factory.mktemp("two_mass")
    for script in ("wall_mass.py", "coupled_mass.py"):
        subprocess.run(
            [
                *(sys.executable, "-m", "pythonfmu", "build", "-f", str(SOURCES / script)),
                *(str(SOURCES / "structure.py"), "-d", "."),
            ],
            cwd=folder,
            check=True,
            capture_output=True,
        )
    return {"WallMass": folder / "WallMass.fmu", "CoupledMass": folder / "CoupledMass.fmu"}


def two_mass_system(order: tuple[str, ...] = ("CoupledMass", "WallMass")) -> SspSystem:
    """The system: components in ``order``, which is the master's transfer order. The
    default lists CoupledMass first, since its output F depends directly on its inputs."""
    components = {
        "WallMass": SspComponent(
            "WallMass",
            "resources/WallMass.fmu",
            {"m1": M1, "k1": K1, "x0": START[0], "v0": START[1]},
            [("F", "input", None), ("x1", "output", None), ("v1", "output", None)],
        ),
        "CoupledMass": SspComponent(
            "CoupledMass",
            "resources/CoupledMass.fmu",
            {"m2": M2, "k2": K2, "kc": KC, "dc": DC, "x0": START[2], "v0": START[3]},
            [
                ("x1", "input", None),
                ("v1", "input", None),
                ("x2", "output", None),
                ("v2", "output", None),
                ("F", "output", None),
            ],
        ),
    }
    connections = [
        Connection.parse("CoupledMass.F", "WallMass.F"),
        Connection.parse("WallMass.x1", "CoupledMass.x1"),
        Connection.parse("WallMass.v1", "CoupledMass.v1"),
    ]
    return SspSystem(
        "two-mass-oscillator",
        {name: components[name] for name in order},
        connections,
        start=0.0,
        stop=END,
        step=0.01,
        system_name="TwoMassOscillator",
        description="Two masses, a wall spring each side and a coupling spring-damper",
    )


@pytest.fixture(scope="module")
def package(fmus, tmp_path_factory) -> Path:
    return write_ssp(two_mass_system(), fmus, tmp_path_factory.mktemp("ssp") / "two_mass.ssp")


def state_matrix() -> np.ndarray:
    """d/dt (x1, v1, x2, v2) = A (x1, v1, x2, v2) of the coupled system."""
    return np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-(K1 + KC) / M1, -DC / M1, KC / M1, DC / M1],
            [0.0, 0.0, 0.0, 1.0],
            [KC / M2, DC / M2, -(K2 + KC) / M2, -DC / M2],
        ]
    )


def modal_solution(t: np.ndarray) -> np.ndarray:
    """(x1, v1, x2, v2) at times ``t``: the sum of the system's (complex, damped) modes,
    s(t) = sum_i c_i phi_i exp(lambda_i t), with A phi_i = lambda_i phi_i and s(0) = START."""
    lam, phi = np.linalg.eig(state_matrix())
    c = np.linalg.solve(phi, np.array(START))
    return (phi @ (c[:, None] * np.exp(np.outer(lam, t)))).real


def test_modal_solution_is_the_solution_of_the_two_mass_system():
    lam = np.linalg.eigvals(state_matrix())
    # two damped modes, both of them present in the response (a real test of the coupling)
    assert np.all(lam.real < 0) and sorted(np.abs(lam.imag).round(3)) == pytest.approx(
        [2.666, 2.666, 8.38, 8.38], abs=1e-3
    )
    t = 1.3
    expected = scipy.linalg.expm(state_matrix() * t) @ np.array(START)
    np.testing.assert_allclose(modal_solution(np.array([t]))[:, 0], expected, atol=1e-15)


def test_the_package_names_nothing_of_the_hydropower_unit(package):
    with zipfile.ZipFile(package) as z:
        ssd = z.read(SSD_FILE).decode()
    assert 'name="TwoMassOscillator"' in ssd
    unit_names = r"hydropower|turbine|shafting|governor|penstock|org\.hydrocosim"
    assert not re.search(unit_names, ssd, re.I)
    system = read_ssp(package)
    assert system.scenario is None and list(system.components) == ["CoupledMass", "WallMass"]


def test_the_generic_master_has_no_hydropower_names():
    folder = Path(hydrocosim.cosim.__file__).parent
    names = r"hydropower|turbine|shafting|governor|penstock|standstill|speed|torque|opening"
    for module in folder.glob("*.py"):
        found = re.findall(names, module.read_text(), re.I)
        assert not found, f"{module.name} names {sorted(set(found))}"


def max_error(frame) -> float:
    exact = modal_solution(frame["time"].to_numpy())
    return max(
        float(np.max(np.abs(frame["WallMass.x1"].to_numpy() - exact[0]))),
        float(np.max(np.abs(frame["CoupledMass.x2"].to_numpy() - exact[2]))),
    )


def errors(package: Path, scheme: str, extrapolation: str, order=None) -> list[float]:
    """Maximum displacement error over [0, END] at each step of :data:`STEPS`."""
    system = read_ssp(package)
    out = []
    with ssp_temp_dir() as tmp:
        files = extract_fmus(package, tmp)
        for step in STEPS:
            at_step = dataclasses.replace(system, step=step)
            algorithm = make_algorithm(scheme, order or at_step.order(), extrapolation)
            result = ssp_execution(at_step, files, algorithm).run()
            assert result.complete, result.message
            assert result.frame["time"].iloc[-1] == pytest.approx(END)
            out.append(max_error(result.frame))
    return out


def observed_orders(errs: list[float]) -> list[float]:
    return [math.log2(a / b) for a, b in itertools.pairwise(errs)]


@pytest.mark.parametrize(
    ("scheme", "extrapolation", "order", "tolerance"),
    [
        ("jacobi", "none", 1.0, 4e-3),
        ("gauss-seidel", "none", 1.0, 3e-3),
        ("jacobi", "linear", 2.0, 4e-4),
        ("gauss-seidel", "linear", 2.0, 3e-4),
    ],
)
def test_coupled_fmus_converge_to_the_modal_solution_at_the_order_of_the_scheme(
    package, scheme, extrapolation, order, tolerance
):
    errs = errors(package, scheme, extrapolation)
    assert errs[0] < tolerance  # at 20 ms, against displacements of 1-2 cm
    assert errs[-1] < errs[0] / (2.0 ** (2 * order) * 0.8)  # two halvings of the step
    assert observed_orders(errs) == pytest.approx([order, order], abs=0.1)


def test_transfer_order_matters_for_a_direct_feedthrough_output(package):
    """WallMass first: its input F is read before CoupledMass has the new x1, v1, so the force
    lags by half a step and extrapolation falls back to first order."""
    errs = errors(package, "jacobi", "linear", order=["WallMass", "CoupledMass"])
    assert observed_orders(errs) == pytest.approx([1.0, 1.0], abs=0.2)


def test_run_ssp_of_a_foreign_package_uses_the_generic_master_only(package, tmp_path):
    out = run_ssp(package, tmp_path / "out")
    assert out.complete and out.scenario is None
    # the package by its file name, not the path as typed (identical files)
    assert out.summary == {"ssp": package.name, "complete": True, "error": None}
    assert list(out.frame.columns) == [
        "time",
        "CoupledMass.x2",
        "CoupledMass.v2",
        "CoupledMass.F",
        "WallMass.x1",
        "WallMass.v1",
    ]
    assert set(out.files) == {"csv", "json", "parquet", "summary"}
    assert out.out_dir == tmp_path / "out"
    assert max_error(out.frame) < 2e-3  # Jacobi, held inputs, at the package's 10 ms


def test_a_foreign_package_transfers_in_the_order_of_its_fmus_declared_dependencies(
    package, fmus, tmp_path
):
    """Listed WallMass first, the package still transfers CoupledMass first (its output F
    depends directly on its inputs, as its ModelStructure declares): the same numbers as the
    package that lists it first, not the half-step lag of the file order."""
    swapped = two_mass_system(("WallMass", "CoupledMass"))
    swapped_ssp = write_ssp(swapped, fmus, tmp_path / "swapped.ssp")
    assert read_ssp(swapped_ssp).order() == ["WallMass", "CoupledMass"]
    frames = [run_ssp(p, write=False).frame for p in (package, swapped_ssp)]
    assert frames[1][frames[0].columns].equals(frames[0])


def test_units_of_a_foreign_system_must_be_defined():
    system = two_mass_system()
    system.components["WallMass"].connectors[0] = ("F", "input", "lbf")
    with pytest.raises(ModelError, match=r"connector unit 'lbf' has no definition"):
        ssd_xml(system)
    system.units["lbf"] = {"kg": 1, "m": 1, "s": -2, "factor": 4.4482216152605}
    assert b'name="lbf"' in ET.tostring(ssd_xml(system))


def test_adaptive_steps_refuse_fmus_that_cannot_restore_their_state(fmus):
    """pythonfmu builds FMUs without canGetAndSetFMUstate unless asked: the master refuses
    error-controlled steps (which repeat rejected steps) with one line naming the FMU, before
    any FMU is instantiated."""
    from hydrocosim.cosim.fmu_simulator import FMUSimulator
    from hydrocosim.cosim.step_control import StepControl

    sims = {name: FMUSimulator(name, path) for name, path in fmus.items()}
    assert not any(s.can_save_state for s in sims.values())
    algorithm = make_algorithm("gauss-seidel", ["CoupledMass", "WallMass"], "linear")
    execution = hydrocosim.cosim.Execution(
        sims, two_mass_system().connections, algorithm, start=0.0, stop=END, step=StepControl()
    )
    with pytest.raises(ModelError) as info:
        execution.run()
    message = str(info.value)
    assert "\n" not in message and "canGetAndSetFMUstate = false" in message
    first = next(iter(fmus))
    assert f"{first} ({fmus[first]})" in message
    assert all(s._fmu is None for s in sims.values())  # nothing was loaded
