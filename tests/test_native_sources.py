"""A native FMU rebuilt from its ``sources/`` by an importer: with the flags an importer may
choose (``-O2 -mfma -march=native``, GNU C's default contraction, no ``-ffp-contract=off``),
GCC and clang give the shipped binary's numbers to the bit, because the sources fix the
floating-point contract themselves (``hc_kernel.h``); without those pragmas the same build
differs. ``fmpy compile`` links no libm (FMI 2.0 and 3.0 alike; the FMI 3.0
``buildDescription.xml`` declares it): the binary fails to load in a host that has no libm
loaded; with the C libraries of the link given (docs/interop.md) it loads and equals the
shipped one."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from native_support import Protocol, run_host

PROTOCOLS = {
    "Shafting": Protocol(
        1.0,
        0.01,
        inputs=[("torque", 0.0, 0.01)],
        outputs=["speed", "x1", "y1", "x2", "r2", "reaction_torque", "angular_acceleration"],
    ),
    "PenstockTurbine": Protocol(
        2.0,
        0.01,
        reals={"T_w": 2.0},
        integers={"formulation": 2},  # per-unit
        inputs=[("speed", 0.0, 1.0), ("opening", 0.0, 1.0), ("opening", 0.5, 0.5)],
        outputs=["torque", "flow", "head"],
    ),
    "GovernorServo": Protocol(
        1.0,
        0.01,
        inputs=[("speed", 0.0, 0.01), ("angular_acceleration", 0.0, 0.002)],
        outputs=["opening", "opening_rate"],
    ),
    "ElasticPenstockTurbine": Protocol(
        1.0,
        0.01,
        integers={"formulation": 2},
        booleans={"surge_tank": True},
        inputs=[("speed", 0.0, 1.0), ("opening", 0.0, 1.0), ("opening", 0.3, 0.7)],
        outputs=["torque", "flow", "head", "tank_level"],
    ),
}
"""What each model does in the C host: enough steps through the equations that a fused
multiply-add anywhere shows in the printed digits."""

FMA_FLAGS = ["-O2", "-mfma", "-march=native"]


def _has_fma() -> bool:
    text = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    return " fma " in text


def _rebuild(fmu: Path, folder: Path, compile_: list[str], strip_pragmas: bool = False) -> Path:
    """``fmu`` with its binary compiled again from its ``sources/`` by ``compile_`` (the
    compiler and flags; the sources, output and ``-lm`` are added)."""
    out = folder / "unzipped"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(out)
    src = out / "sources"
    if strip_pragmas:
        header = src / "hc_kernel.h"
        text = header.read_text()
        start = text.index("#if defined(__clang__)\n#pragma STDC FP_CONTRACT OFF")
        end = text.index("#endif\n", start) + len("#endif\n")
        header.write_text(text[:start] + text[end:])
    library = next((out / "binaries" / "linux64").glob("*.so"))
    library.unlink()
    c_files = sorted(p.name for p in src.glob("*.c"))
    subprocess.run(
        [*compile_, "-shared", "-fPIC", "-o", str(library), *c_files, "-lm"], cwd=src, check=True
    )
    rebuilt = folder / fmu.name
    with zipfile.ZipFile(rebuilt, "w") as zf:
        for p in sorted(out.rglob("*")):
            if p.is_file():
                zf.write(p, str(p.relative_to(out)))
    return rebuilt


@pytest.mark.parametrize("model", list(PROTOCOLS))
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_a_source_build_with_fma_equals_the_shipped_binary(
    native_host, native_fmus, compiler, model, tmp_path
):
    assert shutil.which(compiler), f"{compiler} is not installed (.ci/run installs it)"
    assert _has_fma(), "this machine has no FMA: the test needs one"
    shipped = run_host(native_host, native_fmus[model], PROTOCOLS[model], tmp_path / "a")
    fmu = _rebuild(native_fmus[model], tmp_path, [compiler, *FMA_FLAGS])
    rebuilt = run_host(native_host, fmu, PROTOCOLS[model], tmp_path / "b")
    assert shipped.returncode == rebuilt.returncode == 0
    assert np.array_equal(rebuilt.rows, shipped.rows)


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_without_the_pragmas_the_fma_build_differs(native_host, native_fmus, compiler, tmp_path):
    """What the test above would see if the sources did not fix the contract: the elastic
    penstock's columns move in the last bits."""
    assert _has_fma(), "this machine has no FMA: the test needs one"
    model = "ElasticPenstockTurbine"
    shipped = run_host(native_host, native_fmus[model], PROTOCOLS[model], tmp_path / "a")
    fmu = _rebuild(native_fmus[model], tmp_path, [compiler, *FMA_FLAGS], strip_pragmas=True)
    rebuilt = run_host(native_host, fmu, PROTOCOLS[model], tmp_path / "b")
    difference = np.abs(rebuilt.rows - shipped.rows).max()
    assert 0.0 < difference < 1e-13


@pytest.mark.slow  # two CMake configurations and builds a version: 30-45 s
@pytest.mark.parametrize("kinds", ["native_fmus", "native_fmus3"])
def test_fmpy_compile_links_no_libm_and_the_workaround(native_host, kinds, request, tmp_path):
    from fmpy.build import build_platform_binary

    fmu = request.getfixturevalue(kinds)["GovernorServo"]
    p = Protocol(0.5, 0.01, inputs=[("speed", 0.0, 0.01)], outputs=["opening"])
    shipped = run_host(native_host, fmu, p, tmp_path / "shipped")
    runs = {}
    for case, options in (("as is", None), ("with -lm", {"CMAKE_C_STANDARD_LIBRARIES": "-lm"})):
        folder = tmp_path / case.replace(" ", "-")
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(folder / "fmu")
        for library in (folder / "fmu" / "binaries").rglob("*.so"):
            library.unlink()
        (folder / "build").mkdir()
        build_platform_binary(folder / "fmu", build_dir=folder / "build", cmake_options=options)
        rebuilt = folder / fmu.name
        with zipfile.ZipFile(rebuilt, "w") as zf:
            for f in sorted((folder / "fmu").rglob("*")):
                if f.is_file():
                    zf.write(f, str(f.relative_to(folder / "fmu")))
        runs[case] = run_host(native_host, rebuilt, p, folder)
    assert runs["as is"].returncode == 3
    assert "undefined symbol" in runs["as is"].fails[0], runs["as is"].fails
    assert runs["with -lm"].returncode == 0
    assert np.array_equal(runs["with -lm"].rows, shipped.rows)
