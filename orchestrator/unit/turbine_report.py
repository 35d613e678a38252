"""The report of a surface-cluster fit (``hydrocosim turbine fit``): each fitted surface against
the table per opening region, the residuals, and the coefficients (docs/turbine.md).

Files: ``report.md`` (the coefficients and the residuals per region), ``fit.json`` (the same,
machine-readable), ``residuals.csv`` (every row with its region, fitted values and residuals),
and the plots ``torque.png``, ``flow.png`` (the surfaces against the data along speed at the
head nearest rated, one panel per region) and ``residuals.png``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from hydrocosim.fmus.physics.turbine import steady_characteristic

from ..results import atomic_write, write_json
from .turbine_fit import REGION_COUNT, TurbineFit


def _rated_slice(table: pd.DataFrame) -> pd.DataFrame:
    """The rows at the head nearest rated (H = 1)."""
    heads = np.unique(table["head"].to_numpy())
    head = heads[np.argmin(np.abs(heads - 1.0))]
    return table[table["head"] == head]


def plot_surface(fit: TurbineFit, quantity: str, fig: Figure | None = None) -> Figure:
    """``torque`` or ``flow`` against speed, one panel per region: the table's rows (dots) and
    the fitted surface (lines), per opening, at the head nearest rated."""
    fig = fig or Figure(figsize=(12.0, 4.0), layout="constrained")
    rows = _rated_slice(fit.table)
    head = float(rows["head"].iloc[0])
    axes = fig.subplots(1, REGION_COUNT, sharey=True)
    index = 1 if quantity == "torque" else 0
    for k, ax in enumerate(axes, start=1):
        part = rows[rows["region"] == k]
        for opening, group in part.groupby("opening"):
            speed = group["speed"].to_numpy()
            line = ax.plot(speed, group[quantity].to_numpy(), "o", ms=3)[0]
            grid = np.linspace(speed.min(), speed.max(), 50)
            values = [
                steady_characteristic(fit.runner, x, float(opening), head)[index] for x in grid
            ]
            ax.plot(grid, values, "-", lw=0.8, color=line.get_color(), label=f"Y = {opening:.3g}")
        ax.set_title(f"region {k}: c_y{k} = {fit.runner.region_coefficients[k - 1]:.4g}")
        ax.set_xlabel("speed X [pu]")
        if len(part):
            ax.legend(fontsize=6, ncol=2)
    axes[0].set_ylabel(f"{quantity} [pu] at H = {head:g}")
    fig.suptitle(f"{quantity}: the table (dots) and the fitted surface cluster (lines)")
    return fig


def plot_residuals(fit: TurbineFit, fig: Figure | None = None) -> Figure:
    """Torque and flow residuals (fit minus table) against opening, by region."""
    fig = fig or Figure(figsize=(10.0, 4.0), layout="constrained")
    axes = fig.subplots(1, 2)
    t = fit.table
    for ax, quantity in zip(axes, ("torque", "flow"), strict=True):
        for k in range(1, REGION_COUNT + 1):
            part = t[t["region"] == k]
            ax.plot(part["opening"], part[f"{quantity}_residual"], ".", ms=3, label=f"region {k}")
        for limit in fit.runner.region_limits:
            ax.axvline(limit, color="k", lw=0.6, ls="--")
        ax.set_xlabel("opening Y [pu]")
        ax.set_ylabel(f"{quantity} residual [pu]")
        ax.legend(fontsize=7)
    fig.suptitle("residuals of the fit (fit minus table); dashed: the region limits")
    return fig


def report_text(fit: TurbineFit) -> str:
    """``report.md``: the coefficients and the residuals per region."""
    how = "chosen by the fit (auto:3)" if fit.regions_chosen else "given"
    source = fit.source if fit.source is not None else "a table"
    lines = [
        "# Surface-cluster fit",
        "",
        f"Table: {source} ({fit.kind}, {len(fit.table)} rows); region limits {how}.",
        f"RMS residual: torque {fit.torque_rms:.3g} pu, flow {fit.flow_rms:.3g} pu.",
        "",
        "| parameter | value |",
        "|---|---|",
        *(f"| `{n}` | {v:.10g} |" for n, v in fit.runner.as_dict().items()),
        "",
        "| region | openings | rows | torque rms | torque max | flow rms | flow max |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in fit.region_summaries():
        hi = "" if math.isinf(s.openings[1]) else f"{s.openings[1]:.4g}"
        lines.append(
            f"| {s.region} | [{s.openings[0]:.4g}, {hi}) | {s.rows} | {s.torque_rms:.3g} | "
            f"{s.torque_max:.3g} | {s.flow_rms:.3g} | {s.flow_max:.3g} |"
        )
    lines += ["", "Plots: torque.png, flow.png (per region), residuals.png.", ""]
    return "\n".join(lines)


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""

    def write(p: Path) -> None:
        p.write_text(text)

    return atomic_write(path, write)


def write_report(fit: TurbineFit, folder: Path, plots: bool = True) -> dict[str, Path]:
    """Write the report files into ``folder`` (created); the paths by name."""
    from .plotting import save_figure

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = {
        "report": write_text(folder / "report.md", report_text(fit)),
        "fit": write_json(folder / "fit.json", fit.as_dict()),
        "residuals": write_text(folder / "residuals.csv", fit.table.to_csv(index=False)),
    }
    if plots:
        files["torque_plot"] = save_figure(plot_surface(fit, "torque"), folder / "torque.png")
        files["flow_plot"] = save_figure(plot_surface(fit, "flow"), folder / "flow.png")
        files["residuals_plot"] = save_figure(plot_residuals(fit), folder / "residuals.png")
    return files


@dataclass(frozen=True)
class FitOutput:
    """What :func:`hydrocosim.api.turbine_fit` made: the fit and the files it wrote."""

    fit: TurbineFit
    """The fitted runner and its residuals."""
    parameter_set: Path | None
    """The parameter set file written, if an output was given."""
    report: dict[str, Path]
    """The report's files by name (empty if none was written)."""
