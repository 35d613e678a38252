"""Build ``CGovernorServo.fmu``: block B written in C (``fmus/c_governor``), compiled with the
system C compiler against the FMI 2.0 headers that fmpy ships (``hydrocosim build --c-governor``).

The FMU is the stand-in "block from another tool": the same interface as GovernorServo.fmu and
the same algorithm (docs/interop.md). Only the platform it is built on gets a binary
(``binaries/linux64`` or ``binaries/darwin64``); the C source is included under ``sources/``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

MODEL_IDENTIFIER = "CGovernorServo"
SOURCE_DIR = Path(__file__).resolve().parent / "c_governor"
C_SOURCE = SOURCE_DIR / "governor_servo.c"
MODEL_DESCRIPTION = SOURCE_DIR / "modelDescription.xml"
CFLAGS = ("-shared", "-fPIC", "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra")
"""No fused multiply-add contraction, no fast-math: the result must match the Python block
bit for bit (same operations in the same order)."""


class CBuildError(RuntimeError):
    """The C governor could not be compiled (no compiler, compiler error, no FMI headers)."""


def fmi2_header_dir() -> Path:
    """Folder of ``fmi2Functions.h``: the ``c-code`` folder of the installed fmpy."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise CBuildError(f"no fmi2Functions.h in {folder}; expected fmpy >= 0.3 with c-code/")
    return folder


def _platform() -> tuple[str, str]:
    """(FMI 2.0 binaries folder, shared-library suffix) of this machine."""
    if sys.platform.startswith("linux"):
        return "linux64", ".so"
    if sys.platform == "darwin":
        return "darwin64", ".dylib"
    raise CBuildError(
        f"building the C governor on {sys.platform} is not supported (linux, "
        "macOS); use a compiler of that platform and the same source"
    )


def compiler() -> str:
    """The C compiler: ``$CC``, else ``cc`` or ``gcc`` on the PATH."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return name
    raise CBuildError("no C compiler found: set CC or install gcc (apt-get install gcc)")


def build_c_governor(out_dir: Path | str) -> Path:
    """Compile ``fmus/c_governor/governor_servo.c`` and zip ``CGovernorServo.fmu`` into
    ``out_dir``; returns its path (written to a temporary name, then renamed).

    The command is ``$CC -shared -fPIC -std=c99 -O2 -ffp-contract=off -I<fmpy>/c-code
    -o CGovernorServo.so governor_servo.c -lm``.
    """
    folder, suffix = _platform()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="hydrocosim_c_") as tmp:
        library = Path(tmp) / f"{MODEL_IDENTIFIER}{suffix}"
        command = [
            compiler(),
            *CFLAGS,
            f"-I{fmi2_header_dir()}",
            "-o",
            str(library),
            str(C_SOURCE),
            "-lm",
        ]
        if sys.platform == "darwin":
            command[1] = "-dynamiclib"
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise CBuildError(f"{' '.join(command)} failed:\n{done.stderr.strip()}")
        partial = out / f".{MODEL_IDENTIFIER}.fmu.partial"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as fmu:
            fmu.write(MODEL_DESCRIPTION, "modelDescription.xml")
            fmu.write(library, f"binaries/{folder}/{library.name}")
            fmu.write(C_SOURCE, f"sources/{C_SOURCE.name}")
        final = out / f"{MODEL_IDENTIFIER}.fmu"
        os.replace(partial, final)
    return final
