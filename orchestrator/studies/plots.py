"""Plots of studies: a metric against one input, heat maps over two, the Pareto front."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..results import atomic_write
from ..unit.describe import metric_label

SWEEP_METRICS = ("speed_max", "head_max", "rotor_amplitude_max", "settled_amplitude")
"""Metrics plotted by :func:`sweep_plots` (those a run has)."""


def _figure():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    plt = _figure()
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=110, bbox_inches="tight"))
    plt.close(fig)
    return path


def sweep_plots(
    frame: pd.DataFrame, inputs: Sequence[str], folder: Path, metrics: Sequence[str] = ()
) -> dict[str, Path]:
    """One input: every metric against it (one figure). Two inputs: a heat map per metric
    (grid) or a coloured scatter (sample). More: each metric against each input."""
    ok = frame[frame["status"] == "complete"]
    metrics = [m for m in (metrics or SWEEP_METRICS) if m in ok and ok[m].notna().any()]
    if ok.empty or not metrics:
        return {}
    plt = _figure()
    out: dict[str, Path] = {}
    if len(inputs) == 2:
        x, y = inputs
        for m in metrics:
            fig, ax = plt.subplots(figsize=(5.0, 4.0))
            table = ok.pivot_table(index=y, columns=x, values=m, aggfunc="mean")
            if table.size == len(ok) and table.notna().all().all() and min(table.shape) > 1:
                mesh = ax.pcolormesh(
                    table.columns.to_numpy(), table.index.to_numpy(), table.to_numpy(),
                    shading="nearest",
                )  # fmt: skip
            else:
                mesh = ax.scatter(ok[x], ok[y], c=ok[m], s=30)
            fig.colorbar(mesh, ax=ax, label=metric_label(m))
            ax.set_xlabel(metric_label(x))
            ax.set_ylabel(metric_label(y))
            ax.set_title(f"{m} over {x}, {y}")
            name = f"heatmap-{m}"
            out[name] = _save(fig, folder / f"{name}.png")
        return out
    for x in inputs:
        fig, axes = plt.subplots(len(metrics), 1, figsize=(5.0, 2.2 * len(metrics)), sharex=True)
        axes = np.atleast_1d(axes)
        order = ok.sort_values(x)
        for ax, m in zip(axes, metrics, strict=True):
            ax.plot(order[x], order[m], "o-" if len(inputs) == 1 else "o", ms=3)
            ax.set_ylabel(metric_label(m).replace(" [", "\n["), fontsize="small")
            ax.grid(alpha=0.3)
        axes[-1].set_xlabel(metric_label(x))
        fig.suptitle(f"metrics against {x}")
        name = f"metrics-vs-{x}"
        out[name] = _save(fig, folder / f"{name}.png")
    return out


def pareto_plot(
    pareto: pd.DataFrame,
    evaluated: pd.DataFrame,
    paper: pd.DataFrame,
    path: Path,
    x: str = "speed_rise",
    y: str = "head_rise",
    limits: tuple[float, float] | None = None,
    title: str = "",
) -> Path:
    """The Pareto set (and every feasible evaluation) in (``x``, ``y``) beside the paper's
    laws (columns ``case``, ``x``, ``y``, ``source`` = ``paper`` or ``simulated``): the whole
    front, and a close-up around the paper's laws."""
    plt = _figure()
    panels = 2 if len(paper) else 1
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.4), squeeze=False)
    front = pareto.sort_values(x)
    for k, ax in enumerate(axes[0]):
        if len(evaluated):
            ax.scatter(100 * evaluated[x], 100 * evaluated[y], s=6, c="0.75", label="evaluated")
        ax.plot(100 * front[x], 100 * front[y], "o-", c="C0", ms=3, lw=1, label="Pareto set")
        for source, marker, colour in (("paper", "s", "C3"), ("simulated", "x", "k")):
            sub = paper[paper["source"] == source] if "source" in paper else paper.iloc[:0]
            if not len(sub):
                continue
            label = "paper's laws, " + ("printed" if source == "paper" else "run here")
            ax.scatter(100 * sub[x], 100 * sub[y], marker=marker, c=colour, s=30, label=label)
            if source == "paper" and k == panels - 1:
                for _, r in sub.iterrows():
                    ax.annotate(
                        str(r["case"]), (100 * r[x], 100 * r[y]), fontsize=7,
                        xytext=(3, 3), textcoords="offset points",
                    )  # fmt: skip
        if limits is not None:
            ax.axvline(100 * limits[0], ls="--", c="0.4", lw=0.8)
            ax.axhline(100 * limits[1], ls="--", c="0.4", lw=0.8)
        if k == 1:
            px = 100 * pd.concat([paper[x], paper.get(f"paper_{x}", paper[x])]).dropna()
            py = 100 * pd.concat([paper[y], paper.get(f"paper_{y}", paper[y])]).dropna()
            ax.set_xlim(px.min() - 4, px.max() + 4)
            ax.set_ylim(max(py.min() - 6, 0), py.max() + 4)
            ax.set_title("close-up: the paper's laws", fontsize=9)
        elif title:
            ax.set_title(title, fontsize=9)
        ax.set_xlabel(f"{x} [%]")
        ax.set_ylabel(f"{y} [%]")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    return _save(fig, path)


def residual_plot(table: pd.DataFrame, path: Path) -> Path:
    """Targets, start and fitted values case by case, one panel per target key."""
    plt = _figure()
    keys = list(dict.fromkeys(table["key"]))
    fig, axes = plt.subplots(len(keys), 1, figsize=(6.4, 2.6 * len(keys)), squeeze=False)
    for ax, key in zip(axes[:, 0], keys, strict=True):
        sub = table[table["key"] == key]
        x = np.arange(len(sub))
        ax.plot(x, sub["target"], "s", c="C3", label="target")
        ax.plot(x, sub["start"], "o", mfc="none", c="0.4", label="start")
        ax.plot(x, sub["fitted"], "o", c="C0", label="fitted")
        ax.set_xticks(x, sub["scenario"], rotation=45, fontsize=7)
        ax.set_ylabel(metric_label(key))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return _save(fig, path)
