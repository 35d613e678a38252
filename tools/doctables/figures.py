"""Figures of the docs drawn from the code."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path


# -- figures ----------------------------------------------------------------------------------
def coupling_figure(path: Path) -> Path:
    """docs/figures/coupling.png: the unit's blocks and every connection the master makes
    (``hydrocosim.unit.interface.unit_connections``), drawn from the code."""
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    from hydrocosim.unit.interface import LOAD_TORQUE_INPUT, unit_connections
    from hydrocosim.unit.plotting import save_figure

    where = {
        "GovernorServo": (0.5, 0.78),
        "PenstockTurbine": (0.18, 0.36),
        "Shafting": (0.82, 0.36),
    }
    what = {
        "GovernorServo": "PID governor and servomotor\n(or a closure law)",
        "PenstockTurbine": "water column and\nsurface-cluster turbine",
        "Shafting": "unit speed and rotor\nlateral vibration",
    }
    fig = Figure(figsize=(7.2, 3.9))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    for name, (x, y) in where.items():
        ax.add_patch(
            FancyBboxPatch((x - 0.14, y - 0.09), 0.28, 0.18, boxstyle="round,pad=0.01",
                           fc="#e8f0fa", ec="#2a5d9f", lw=1.2)
        )  # fmt: skip
        ax.text(x, y + 0.035, f"{name}.fmu", ha="center", weight="bold", fontsize=9)
        ax.text(x, y - 0.04, what[name], ha="center", va="center", fontsize=7.5)
    edges: dict[tuple[str, str], list[str]] = {}
    for c in unit_connections():
        edges.setdefault((c.source.block, c.target.block), []).append(c.source.variable)
    half = (0.15, 0.10)  # half width and height of a box, with a margin

    def edge_point(centre: tuple[float, float], d: tuple[float, float]) -> tuple[float, float]:
        t = min(half[0] / abs(d[0]) if d[0] else 9.0, half[1] / abs(d[1]) if d[1] else 9.0)
        return centre[0] + t * d[0], centre[1] + t * d[1]

    for (a, b), names in edges.items():
        (x0, y0), (x1, y1) = where[a], where[b]
        length = ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5
        d = ((x1 - x0) / length, (y1 - y0) / length)
        n = (-d[1], d[0])  # to the left of the direction of flow
        side = 0.035 if (b, a) in edges else 0.0  # two-way pairs: one arrow each side
        p0, p1 = edge_point((x0, y0), d), edge_point((x1, y1), (-d[0], -d[1]))
        p0 = (p0[0] + side * n[0], p0[1] + side * n[1])
        p1 = (p1[0] + side * n[0], p1[1] + side * n[1])
        ax.add_patch(
            FancyArrowPatch(p0, p1, arrowstyle="-|>", mutation_scale=12, lw=1.0, color="0.25")
        )
        off = 0.03 if side else 0.0
        mx, my = (p0[0] + p1[0]) / 2 + off * n[0], (p0[1] + p1[1]) / 2 + off * n[1]
        ax.text(mx, my, ", ".join(names), ha="center", va="center", fontsize=7.5, color="0.15",
                bbox={"fc": "white", "ec": "none", "pad": 1})  # fmt: skip
    block, variable = LOAD_TORQUE_INPUT
    x, y = where[block]
    ax.annotate(
        f"{variable}\n(the scenario's load)", (x + 0.1, y - 0.09), xytext=(x + 0.1, y - 0.27),
        ha="center", fontsize=7.5, arrowprops={"arrowstyle": "-|>", "color": "0.25"},
    )  # fmt: skip
    ax.text(
        0.02, 0.04, "one master (hydrocosim.cosim on fmpy) exchanges these at every\n"
        "communication step: Gauss-Seidel with extrapolation, 10 ms by default",
        fontsize=7, color="0.35",
    )  # fmt: skip
    return save_figure(fig, path, dpi=120)


FIGURES: dict[str, Callable[[Path], Path]] = {"coupling.png": coupling_figure}
"""Figures of the docs made from the code (written into docs/figures/ by this command)."""
