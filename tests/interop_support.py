"""Helpers of the interop tests: FMUs built once per session, tool imports that skip cleanly."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
from extras import importorskip

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def short_scenario(tmp_path: Path, kind: str, end: float = 2.0) -> Path:
    """A short scenario file: ``steady``, ``load`` (−5 % at 1 s) or ``closure`` (case 1.1)."""
    head = {
        "steady": '[scenario]\ncase = "steady"\nformulation = "deviation"\n'
        'parameter_set = "table1"\n',
        "load": '[scenario]\ncase = "load-5"\nformulation = "deviation"\n'
        'parameter_set = "table1"\n',
        "closure": '[scenario]\ncase = "1.1"\nformulation = "per-unit"\nparameter_set = "fit5"\n',
    }[kind]
    body = f"end_time = {end}\n\n[coupling]\nstep = 0.01\n"
    if kind == "load":
        body += "\n[load]\nchanges = [{ time = 1.0, value = -0.05 }]\n"
    if kind == "closure":
        body += '\n[governor]\nmode = "law"\nlaw = [[0.0, 1.0], [4.0, 0.7], [20.0, 0.0]]\n'
    path = tmp_path / f"{kind}.toml"
    path.write_text(head + body)
    return path


def max_abs_diff(a, b) -> float:
    """max |a - b| of two equally long series."""
    return float(np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))))


def require_libcosim():
    """Skip unless libcosimpy imports."""
    return importorskip("libcosimpy", "interop")


def require_ecos():
    """Skip unless ecospy imports (after loading the tbb wheel's libtbb)."""
    from hydrocosim.interop.tools import load_ecospy

    try:
        return load_ecospy()
    except (ImportError, OSError) as exc:
        if importlib.util.find_spec("ecospy") is None:
            importorskip("ecospy", "interop")
        raise AssertionError(f"ecospy is installed but cannot be imported: {exc}") from None
