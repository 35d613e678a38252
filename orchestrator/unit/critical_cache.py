"""The shaft's critical speeds on disk, computed once per set of parameter values.

A run's summary and plots mark the forward critical speed of its shaft
(:func:`hydrocosim.unit.rotor.critical_speeds`), a linearisation at some thirty speeds (about
0.6 s). The result depends only on the Shafting parameter values and on the code that computes
it, so it is kept in the FMU cache folder (``critical-speeds/<key>.json``, beside the built
FMUs: ``$HYDROCOSIM_FMU_DIR`` or the user cache), keyed by a hash of the values, the speed grid
and the sources of the computation: every later run, in any process, reads it.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

FOLDER = "critical-speeds"
"""Sub-folder of the FMU cache folder."""


@lru_cache(maxsize=1)
def _code_digest() -> str:
    """Digest of the sources the critical speeds come from (a change computes them anew)."""
    from hydrocosim.fmus.physics import rotor_linear, shaft_forces, shafting, turbine

    digest = hashlib.sha256()
    rotor = Path(__file__).with_name("rotor.py")  # read, not imported: rotor imports this module
    physics = (rotor_linear, shafting, shaft_forces, turbine)
    for path in (rotor, *(Path(str(m.__file__)) for m in physics)):
        digest.update(path.read_bytes())
    return digest.hexdigest()


def key(values: Mapping[str, Any]) -> str:
    """The cache key of a computation with these inputs (parameter values, speeds, ...)."""
    text = json.dumps(dict(sorted(values.items())), sort_keys=True, default=repr)
    return hashlib.sha256((text + _code_digest()).encode()).hexdigest()[:24]


def folder() -> Path:
    """Where the results are kept."""
    from hydrocosim.fmus.build import default_fmu_dir

    return default_fmu_dir() / FOLDER


def load(name: str) -> list[dict[str, Any]] | None:
    """The records kept under ``name``, or ``None`` (missing or unreadable)."""
    try:
        data = json.loads((folder() / f"{name}.json").read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, list) else None


def store(name: str, records: list[dict[str, Any]]) -> None:
    """Keep ``records`` under ``name`` (atomically; a folder that cannot be written is not an
    error: the next run computes them again)."""
    try:
        target = folder()
        target.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target, prefix=f".{name}.", suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            json.dump(records, fh)
        os.replace(tmp, target / f"{name}.json")
    except OSError:
        pass
