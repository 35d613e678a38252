"""pythonfmu FMUs in this interpreter: what their slaves do to the host's ``sys.path``.

A pythonfmu (or pythonfmu3) FMU runs its Python slave in the host interpreter: when
instantiated it puts its extracted ``resources`` folder on ``sys.path`` and imports
``pythonfmu`` from there unless the host already has it. :func:`import_host_pythonfmu` makes
the host's own copy win; :func:`take_off_sys_path` removes the folder again when the FMU's
instance or library goes.
"""

from __future__ import annotations

import contextlib
import importlib
import sys
from pathlib import Path


def take_off_sys_path(folder: str | Path) -> None:
    """Remove ``folder`` and anything under it from ``sys.path`` (a pythonfmu FMU puts its
    extracted resources folder there when instantiated)."""
    root = str(folder)
    sys.path[:] = [p for p in sys.path if not (isinstance(p, str) and p.startswith(root))]


def import_host_pythonfmu(generation_tool: str | None) -> None:
    """Import the host's own pythonfmu (pythonfmu3) before loading an FMU made with it.

    Without this, the host's ``pythonfmu`` would be the FMU's temporary copy (deleted when the
    FMU is closed), which breaks a later ``pythonfmu`` build in the same process.
    """
    tool = (generation_tool or "").lower()
    name = (
        "pythonfmu3"
        if tool.startswith("pythonfmu3")
        else "pythonfmu"
        if tool.startswith("pythonfmu")
        else None
    )
    if name is not None:
        with contextlib.suppress(ImportError):
            importlib.import_module(name)
