"""Write the complete characteristic (Suter table) of the Francis runner of ``fit5``:
``python tools/francis_table.py [OUT.csv]`` (default ``scenarios/turbine/francis-fit5.csv``),
and with ``--points [OUT.csv]`` its first-quadrant points per unit of the rated point
(``opening, speed, head, flow, torque``, the input of ``hydrocosim turbine fit``; default
``scenarios/turbine/francis-fit5-points.csv``).

The runner is :func:`hydrocosim.fmus.physics.francis.fit5_runner` (docs/characteristic.md, The
runner of fit5), tabulated by :func:`hydrocosim.fmus.physics.suter.tabulate` on the default
grid at :data:`~hydrocosim.fmus.physics.francis.FIT5_OPENINGS`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from hydrocosim.fmus.physics import francis, suter, suter_file

DEFAULT = Path(__file__).resolve().parents[1] / "scenarios" / "turbine" / "francis-fit5.csv"
POINTS = DEFAULT.with_name("francis-fit5-points.csv")
#: The grid of the points: openings, speeds and heads [pu] of the first quadrant, around the
#: closure laws' and load steps' range.
POINT_OPENINGS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1)
POINT_SPEEDS = (0.6, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4, 1.6, 1.8)
POINT_HEADS = (0.8, 0.9, 1.0, 1.1, 1.2, 1.3)


def comments(runner: francis.FrancisRunner) -> list[str]:
    """The table file's comment lines: what it is, the design data, the convention."""
    return [
        "Complete characteristic (Suter form) of the Francis runner of the parameter set fit5.",
        "Written by tools/francis_table.py from hydrocosim.fmus.physics.francis (Euler turbine",
        "equation with velocity triangles, shock and whirl losses; docs/characteristic.md).",
        "x = pi + atan2(q, n) [rad]; WH = h/(q^2 + n^2), WB = m/(q^2 + n^2); q, n, h, m per unit",
        f"of the rated point H_r = {runner.H_r:g} m, Q_r = {runner.Q_r:g} m3/s, omega_r = "
        f"{runner.omega_r:g} rad/s, M_r = {runner.M_r:g} N m.",
        f"Design: r1 = {runner.r1:g} m, b1 = {runner.b1:g} m, r2 = {runner.r2:g} m, beta1 = "
        f"{runner.beta1:.4f} deg, beta2 = {runner.beta2:.4f} deg, alpha1_r = "
        f"{runner.alpha1_r:.4f} deg,",
        f"k_f = {runner.k_f:.6g} 1/m^4, k_d = {runner.k_d:.6g} N m s^2, blend = {runner.blend:g}.",
    ]


def francis_fit5_table() -> tuple[suter.SuterTable, list[str]]:
    """The table and its comment lines."""
    runner = francis.fit5_runner()
    table = suter.tabulate(
        lambda q, n, y: francis.per_unit_head_torque(runner, q, n, y),
        francis.FIT5_OPENINGS,
        source=str(DEFAULT),
    )
    return table, comments(runner)


def francis_fit5_points():
    """The runner's per-unit points (Y, X, H, Q, M) on the point grid, the flow at each head
    found on the runner itself (``scipy.optimize.brentq``)."""
    import pandas as pd
    from scipy.optimize import brentq

    runner = francis.fit5_runner()
    rows = []
    for y in POINT_OPENINGS:
        for x in POINT_SPEEDS:
            for h in POINT_HEADS:
                q = brentq(
                    lambda q, x=x, y=y, h=h: francis.per_unit_head_torque(runner, q, x, y)[0] - h,
                    1e-6,
                    3.0,
                    xtol=1e-15,
                    rtol=1e-15,
                )
                rows.append((y, x, h, q, francis.per_unit_head_torque(runner, q, x, y)[1]))
    return pd.DataFrame(rows, columns=["opening", "speed", "head", "flow", "torque"])


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--points"]:
        out = Path(args[1]) if len(args) > 1 else POINTS
        francis_fit5_points().to_csv(out, index=False)
        print(out)
        return 0
    out = Path(args[0]) if args else DEFAULT
    out.parent.mkdir(parents=True, exist_ok=True)
    table, lines = francis_fit5_table()
    suter_file.write_table(table, out, lines)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
