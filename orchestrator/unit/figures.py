"""The figures of every plot of the unit's layer: a figure of stacked panels and its atomic
PNG file (the run, plant, rotor, suite and step-study plots share them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..results import atomic_write


def figure(
    fig: Figure | None, rows: int, cols: int, size: tuple[float, float]
) -> tuple[Figure, np.ndarray]:
    """``fig`` (a new one of ``size`` [in] if ``None``) with ``rows`` x ``cols`` panels
    sharing the time axis, the axes as a flat array."""
    if fig is None:
        fig = Figure(figsize=size, layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    return fig, axes


def save_figure(fig: Figure, path: Path, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG, atomically."""
    path = Path(path)
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=dpi, metadata={"Software": None}))
    return path
