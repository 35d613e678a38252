"""An FMU file extracted into a temporary folder and its shared library loaded through fmpy
(``FMU2Slave`` or ``FMU3Slave``, chosen from the model description), not yet instantiated;
and that folder removed again."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from ..errors import ModelError
from .model import ModelInfo
from .pythonfmu_host import import_host_pythonfmu, take_off_sys_path


def load_fmu(path: Path, model: ModelInfo, instance_name: str) -> tuple[str, Any]:
    """Extract ``path`` into a temporary folder and load its shared library through fmpy.

    Returns the folder and the fmpy slave object, not yet instantiated; :class:`ModelError`
    if either fails.
    """
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    try:
        unzipdir = extract(str(path))
    except Exception as exc:
        raise ModelError(f"cannot extract {path}: {exc}") from exc
    cls = FMU3Slave if model.fmi_version.startswith("3.") else FMU2Slave
    import_host_pythonfmu(model.generation_tool)
    try:
        fmu = cls(
            guid=model.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=model.model_identifier,
            instanceName=instance_name,
        )
    except Exception as exc:
        shutil.rmtree(unzipdir, ignore_errors=True)
        raise ModelError(f"cannot load the binary of {path} for this platform: {exc}") from exc
    return unzipdir, fmu


def remove_extracted(unzipdir: str | Path) -> None:
    """Remove an extracted FMU's folder, and take it off ``sys.path`` (where a pythonfmu
    FMU's instance put its resources)."""
    take_off_sys_path(str(unzipdir))
    shutil.rmtree(unzipdir, ignore_errors=True)
