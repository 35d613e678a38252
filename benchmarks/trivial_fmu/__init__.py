"""Trivial FMUs of the master-overhead benchmark: built into a folder on demand.

* ``TrivialC.fmu`` — FMI 2.0 co-simulation FMU in C (``trivial.c``, compiled with the system C
  compiler against the FMI 2.0 headers that fmpy ships); its calls cost next to nothing, so a
  master stepping it measures the master and the FMI call path.
* ``TrivialPy.fmu`` — the same interface as a pythonfmu FMU (``bench_trivial_py.py``): the FMU
  calls then go through pythonfmu's C wrapper into the host interpreter, as the project's FMUs do.

Both have one real input ``u`` (value reference 0) and one real output ``y`` (value reference 1)
and copy u to y in ``doStep``.
"""

from __future__ import annotations

import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

C_GUID = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}"

_MODEL_DESCRIPTION = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TrivialC" guid="{guid}"
    description="Trivial FMU: one input, one output, doStep copies the input"
    generationTool="hydrocosim benchmarks" variableNamingConvention="flat"
    numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TrivialC" canHandleVariableCommunicationStepSize="true"
      canNotUseMemoryManagementFunctions="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"
        initial="exact">
      <Real start="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


def _platform_folder() -> tuple[str, str]:
    """FMI 2.0 binaries folder and shared-library suffix of this platform."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = platform.system()
    if system == "Linux":
        return f"linux{bits}", ".so"
    if system == "Darwin":
        return "darwin64", ".dylib"
    return f"win{bits}", ".dll"


def fmi_headers() -> Path:
    """Folder of the FMI 2.0 headers shipped with fmpy."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def build_c_fmu(out_dir: Path, compiler: str | None = None) -> Path:
    """Compile ``trivial.c`` and package ``TrivialC.fmu`` into ``out_dir``; ``RuntimeError``
    if no C compiler is found or the compile fails."""
    cc = compiler or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        raise RuntimeError("no C compiler (cc, gcc or clang) on PATH")
    folder, suffix = _platform_folder()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="trivial_c_") as tmp:
        lib = Path(tmp) / f"TrivialC{suffix}"
        cmd = [
            cc,
            "-O2",
            "-shared",
            "-fPIC",
            "-I",
            str(fmi_headers()),
            str(HERE / "trivial.c"),
            "-o",
            str(lib),
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling trivial.c failed: {proc.stderr.strip()}")
        fmu = out_dir / "TrivialC.fmu"
        with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", _MODEL_DESCRIPTION.format(guid=C_GUID))
            z.write(lib, f"binaries/{folder}/TrivialC{suffix}")
    return fmu


def build_python_fmu(out_dir: Path) -> Path:
    """Build ``TrivialPy.fmu`` (pythonfmu) into ``out_dir``."""
    from pythonfmu.builder import FmuBuilder

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="trivial_py_") as tmp:
        script = Path(tmp) / "bench_trivial_py.py"
        shutil.copy2(HERE / "bench_trivial_py.py", script)
        built = FmuBuilder.build_FMU(script, dest=Path(tmp) / "out")
        fmu = out_dir / "TrivialPy.fmu"
        shutil.copy2(built, fmu)
    return fmu
