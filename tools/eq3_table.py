"""Write the Suter table of the paper's own surface-cluster turbine (Eq. 3 / Eq. 28 with the
coefficients of Eq. 2, first quadrant): ``python tools/eq3_table.py [OUT.csv]`` (default
``scenarios/turbine/eq3-paper.csv``).

Its rated-head section (turbine.steady_characteristic at H = 1, the a-b-c-d path of Eq. 1)
extended by the affinity laws (:func:`hydrocosim.fmus.physics.suter.tabulate_rated_head`);
docs/characteristic.md, The table of Eq. 3, says how far that is from Eq. 3 itself.
"""

from __future__ import annotations

import sys
from pathlib import Path

from hydrocosim.fmus.physics import suter, suter_file, turbine

DEFAULT = Path(__file__).resolve().parents[1] / "scenarios" / "turbine" / "eq3-paper.csv"
#: Openings of the table [pu]: the region limits 0.6 and 0.85 among them (the torque's kinks).
OPENINGS = (0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 1.0, 1.1, 1.2)
COMMENTS = [
    "Suter table of the surface-cluster turbine of the paper (Eq. 3 / Eq. 28, coefficients of",
    "Eq. 2): its rated-head section (H = 1, path a-b-c-d of Eq. 1) in the first quadrant,",
    "extended by the affinity laws, linear in x elsewhere. Written by tools/eq3_table.py.",
    "x = pi + atan2(q, n) [rad]; WH = h/(q^2 + n^2), WB = m/(q^2 + n^2), per unit of rated.",
]


def eq3_table(runner: turbine.SurfaceCluster | None = None) -> suter.SuterTable:
    """The table of a surface-cluster runner (default: the paper's)."""
    chosen = runner or turbine.SurfaceCluster.paper()
    return suter.tabulate_rated_head(
        lambda x, y, h: turbine.steady_characteristic(chosen, x, y, h),
        OPENINGS,
        source=str(DEFAULT),
    )


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else DEFAULT
    out.parent.mkdir(parents=True, exist_ok=True)
    suter_file.write_table(eq3_table(), out, COMMENTS)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
