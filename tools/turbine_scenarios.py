"""Write the scenarios of the Francis runner of fit5 (``scenarios/turbine/``): the eleven
closure laws and the load steps with the characteristic turbine on its table
(``characteristic/``) and with the surface-cluster fit of that table (``fit/``), and, on
request, with the characteristic turbine on the table of the paper's own Eq. 3 (``eq3/``),
from the paper's scenarios (``scenarios/closure/fit5``, ``scenarios/load``), the laws, steps
and coupling unchanged:

    python tools/turbine_scenarios.py [--out DIR] [characteristic|eq3|fit ...]

(default: the shipped ``characteristic`` and ``fit`` under ``scenarios/turbine``).

The characteristic's closure runs have no standstill stop: they go on through the coast-down
to 30 s (docs/characteristic.md).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
TURBINE = SCENARIOS / "turbine"
TABLE = "francis-fit5.csv"
EQ3_TABLE = "eq3-paper.csv"
FIT_SETS = {"closure": "francis-fit5-fit.toml", "load": "francis-table1-fit.toml"}
"""The parameter sets of the surface-cluster fit of the runner in ``runners/`` (``hydrocosim
turbine fit`` on scenarios/turbine/francis-fit5-points.csv, ``--base fit5`` for the closure
laws, ``--base table1`` for the load steps: the paper's T_w and T_ab of each; outside
``scenarios/``, whose every TOML file is a scenario)."""
SOURCES = {"closure": SCENARIOS / "closure" / "fit5", "load": SCENARIOS / "load"}


def characteristic(text: str, kind: str) -> str:
    """A paper scenario as the same case with the characteristic turbine of the table."""
    text = re.sub(
        r"^# (.*?)\. Schema",
        r"# \1, with the characteristic turbine of the Francis runner of fit5"
        r" (scenarios/turbine/francis-fit5.csv). Schema",
        text,
        count=1,
        flags=re.M,
    )
    text = re.sub(
        r'^(description = ".*)"$',
        r'\1; the characteristic turbine of the Francis runner of fit5"',
        text,
        count=1,
        flags=re.M,
    )
    # the characteristic holds in all quadrants: no standstill stop, on to the end time
    text = re.sub(r"^# past standstill.*\n^stop_at_standstill = true\n", "", text, flags=re.M)
    table = f"../../{TABLE}"
    return text.replace(
        "\n[coupling]\n",
        f'\n[fmus]\nturbine = "characteristic"\n\n[turbine]\ncharacteristic = "{table}"\n'
        "\n[coupling]\n",
        1,
    )


def eq3(text: str, kind: str) -> str:
    """A paper scenario as the same case with the characteristic turbine of the table of the
    paper's own surface cluster (scenarios/turbine/eq3-paper.csv)."""
    out = characteristic(text, kind).replace(TABLE, EQ3_TABLE)
    out = out.replace(
        "the characteristic turbine of the Francis runner of fit5",
        "the characteristic turbine of the table of the paper's Eq. 3",
    )
    return out.replace("(scenarios/turbine/francis-fit5.csv)", f"(scenarios/turbine/{EQ3_TABLE})")


def fit(text: str, kind: str) -> str:
    """A paper scenario as the same case with the surface-cluster fit of the table."""
    text = re.sub(
        r"^# (.*?)\. Schema",
        r"# \1, with the surface-cluster fit of the Francis runner of fit5"
        r" (scenarios/turbine/francis-fit5-points.csv). Schema",
        text,
        count=1,
        flags=re.M,
    )
    text = re.sub(
        r'^(description = ".*)"$',
        r'\1; the surface-cluster fit of the Francis runner of fit5"',
        text,
        count=1,
        flags=re.M,
    )
    return re.sub(
        r'^parameter_set = "(fit5|table1)"$',
        f'parameter_set = "../../../../runners/{FIT_SETS[kind]}"',
        text,
        count=1,
        flags=re.M,
    )


SHIPPED = ("characteristic", "fit")
"""The variants shipped under scenarios/turbine/ (``eq3`` is written on request only: the table
of Eq. 3 is the surface cluster's first quadrant, which most closure laws leave before full
closure, docs/characteristic.md)."""


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    variants = {"characteristic": characteristic, "eq3": eq3, "fit": fit}
    root = TURBINE
    if "--out" in args:
        i = args.index("--out")
        root = Path(args[i + 1])
        del args[i : i + 2]
        # the tables beside the folders, as under scenarios/turbine/
        for table in (TABLE, EQ3_TABLE):
            root.mkdir(parents=True, exist_ok=True)
            (root / table).write_bytes((TURBINE / table).read_bytes())
    chosen = args or list(SHIPPED)
    for name in chosen:
        for kind, folder in SOURCES.items():
            out = root / name / kind
            out.mkdir(parents=True, exist_ok=True)
            for source in sorted(folder.glob("*.toml")):
                (out / source.name).write_text(variants[name](source.read_text(), kind))
                print(out / source.name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
