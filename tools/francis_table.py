"""Write the complete characteristic (Suter table) of the Francis runner of ``fit5``:
``python tools/francis_table.py [OUT.csv]`` (default ``scenarios/turbine/francis-fit5.csv``).

The runner is :func:`hydrocosim.fmus.physics.francis.fit5_runner` (docs/characteristic.md, The
runner of fit5), tabulated by :func:`hydrocosim.fmus.physics.suter.tabulate` on the default
grid at :data:`~hydrocosim.fmus.physics.francis.FIT5_OPENINGS`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from hydrocosim.fmus.physics import francis, suter, suter_file

DEFAULT = Path(__file__).resolve().parents[1] / "scenarios" / "turbine" / "francis-fit5.csv"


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


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else DEFAULT
    out.parent.mkdir(parents=True, exist_ok=True)
    table, lines = francis_fit5_table()
    suter_file.write_table(table, out, lines)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
