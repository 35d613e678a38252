"""FMUs of another tool that misbehave (tests/misbehaving_fmu/misbehave.c: ``exit(0)``,
``abort()``, a null-pointer write or a ``doStep`` that never returns, at t >= 1 s), and SSP
packages of them, for the tests of hosts that FMUs kill or hang."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "misbehaving_fmu" / "misbehave.c"
MODES = {"none": 0, "exit": 1, "abort": 2, "segfault": 3, "hang": 4}

MODEL_DESCRIPTION = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{name}" guid="{{{mode}-misbehaving}}"
    generationTool="tests/misbehaving_fmu" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{name}" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous"
        initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="at" valueReference="1" causality="parameter" variability="fixed">
      <Real start="1.0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>
"""

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" name="crash" version="1.0">
  <ssd:System name="Crash">
    <ssd:Elements>
{components}
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="{stop!r}">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{step!r}" /></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""

COMPONENT = """      <ssd:Component name="{name}" source="resources/{name}.fmu"
          type="application/x-fmu-sharedlibrary">
        <ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real /></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>"""


def misbehaving_fmu(folder: Path, name: str, mode: str) -> Path:
    """``folder/<name>.fmu`` (model identifier ``name``) that misbehaves as ``mode`` at 1 s."""
    from hydrocosim.fmus.native.build import fmi_header_dir, host_compiler

    library = folder / f"{name}-{mode}.so"
    subprocess.run(
        [host_compiler(), "-std=c99", "-shared", "-fPIC", f"-DMISBEHAVE={MODES[mode]}",
         f"-I{fmi_header_dir()}", "-o", str(library), str(SOURCE)],
        check=True,
    )  # fmt: skip
    fmu = folder / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", MODEL_DESCRIPTION.format(name=name, mode=mode))
        z.write(library, f"binaries/linux64/{name}.so")
    library.unlink()
    return fmu


def crash_package(folder: Path, mode: str, stop: float = 3.0, step: float = 0.01) -> Path:
    """A package of two components of another tool: ``Clock`` (well behaved) and ``Bomb``
    (misbehaving as ``mode`` at t = 1 s)."""
    folder.mkdir(parents=True, exist_ok=True)
    fmus = {n: misbehaving_fmu(folder, n, m) for n, m in (("Clock", "none"), ("Bomb", mode))}
    pkg = folder / f"crash-{mode}.ssp"
    components = "\n".join(COMPONENT.format(name=n) for n in fmus)
    with zipfile.ZipFile(pkg, "w") as z:
        z.writestr("SystemStructure.ssd", SSD.format(components=components, stop=stop, step=step))
        for n, f in fmus.items():
            z.write(f, f"resources/{n}.fmu")
    return pkg
