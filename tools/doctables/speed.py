"""The tables of the coupling step, the benchmarks and the install: what the figures of
speed and size are (docs/results.md, docs/install.md, benchmarks/README.md, the README)."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from . import ROOT, markdown, num, table


# -- the coupling step (docs/results.md) ------------------------------------------------------
@table("coupling-steps", "steps-decrease-5.json", "steps-case-1.1.json")
def coupling_steps(*studies: dict[str, Any]) -> str:
    rows = []
    for study, name in zip(studies, ("load −5 %", "case 1.1"), strict=True):
        by = {(r["scheme"], r["step"]): r for r in study["rows"]}
        for scheme in dict.fromkeys(r["scheme"] for r in study["rows"]):
            a, b = by.get((scheme, 0.01)), by.get((scheme, 0.001))
            if a is None or b is None:
                continue
            order = study["order"].get(scheme)
            rows.append(
                (
                    name,
                    scheme.replace("gauss-seidel", "Gauss-Seidel")
                    .replace("jacobi", "Jacobi")
                    .replace("+extrapolation", " + extrapolation"),
                    "10 ms / 1 ms",
                    f"{a['speed_error_rel']:.1e} / {b['speed_error_rel']:.1e}",
                    f"{a['head_error_rel']:.1e} / {b['head_error_rel']:.1e}",
                    f"{a['displacement_error_max']:.1e} / {b['displacement_error_max']:.1e}",
                    num(order, ".2f"),
                )
            )
    header = (
        "scenario", "scheme", "step", "speed err (rel)", "head err (rel)", "rotor x1/y1 err [m]",
        "order (speed)",
    )  # fmt: skip
    return markdown(header, rows)


# -- performance (docs/results.md) -----------------------------------------------------------
def _benchmark_module() -> Any:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import run  # benchmarks/run.py: the targets of every section

    return run


@table("benchmark-targets", "bench.json")
def benchmark_targets(bench: dict[str, Any]) -> str:
    run = _benchmark_module()
    rows = []
    for section in run.SECTIONS:
        for t in section.targets:
            met = bench.get("targets_met", {}).get(t.key)
            value = bench.get(t.key)
            shown = "n/a" if value is None else f"{value:.3g}"
            rows.append(
                (
                    t.label,
                    f"`{t.key}`",
                    shown,
                    "n/a" if met is None else ("met" if met else "not met"),
                )
            )
    return markdown(("target", "key", "value", "met"), rows)


@table("benchmark-machine", "bench.json")
def benchmark_machine(bench: dict[str, Any]) -> str:
    m = bench.get("machine", {})
    packages = ", ".join(f"{k} {v}" for k, v in (m.get("packages") or {}).items() if v)
    load = m.get("load_average")
    return (
        f"{m.get('usable_cores')} of {m.get('cores')} cores ({m.get('cpu')}), "
        f"{m.get('memory_gb')} GB, Python {m.get('python')}; {packages}; load average at the "
        f"start {', '.join(f'{x:.2f}' for x in load) if load else 'unknown'}."
    )


def _section_table(section: Any) -> Callable[[dict[str, Any]], str]:
    def render(bench: dict[str, Any]) -> str:
        rows = section.rows(bench)
        if not rows:
            return f"(section {section.name} was not measured: `--no-{section.name}`)"
        header, *body = rows
        return markdown([c or " " for c in header], [[c.strip() for c in r] for r in body])

    return render


for _section in _benchmark_module().SECTIONS:  # one table per section: a new section, a new table
    table(f"benchmark-{_section.name}", "bench.json")(_section_table(_section))


# -- the install (docs/install.md, README.md) -----------------------------------------------
EXTRA_USE = {
    ".": "hydrocosim alone: the command, the Python API, the FMU builds",
    ".[test]": "the README's test command (pytest, hypothesis)",
    ".[studies]": "sweep, optimize, calibrate (Dask, pymoo, bokeh, tomli-w)",
    ".[interop]": "FMI 3.0 pythonfmu FMUs, libcosim, ecos",
    ".[crosscheck]": "the tests against ROSS and RTHYM-MOC",
    ".[bench]": "benchmarks/run.py (pyinstrument, libcosimpy)",
    ".[dev]": "ruff, mypy, pre-commit",
    ".[all]": "every extra: what .ci/run installs",
}


@table("install-extras", "install.json")
def install_extras(install: dict[str, Any]) -> str:
    base = next(e for e in install["extras"] if e["spec"] == ".")
    rows = [
        (
            f'`pip install "{e["spec"]}"`',
            EXTRA_USE.get(e["spec"], ""),
            f"{e['venv_mb']}",
            "" if e["spec"] == "." else f"+{e['venv_mb'] - base['venv_mb']}",
            f"{e['install_s']:.0f}",
        )
        for e in install["extras"]
    ]
    return markdown(("install", "for", "venv [MiB]", "over `.`", "time [s]"), rows)


@table("install-conditions", "install.json")
def install_conditions(install: dict[str, Any]) -> str:
    load = install.get("load_average_at_start")
    r = install["readme_command_1"]
    text = (
        f"Measured at commit {install['commit']} in a fresh clone, Python {install['python']}, "
        f"{install['cores']} cores, a warm pip cache (pip {r['pip']}), load average "
        f"{load[0]:.1f} at the start (other work on the machine: the times are upper bounds)."
        if load
        else f"Measured at commit {install['commit']} in a fresh clone."
    )
    if install.get("readme_commit"):  # the README's commands measured again, later
        again = install.get("readme_load_average_at_start")
        which = "two commands were" if install.get("readme_command_2") else "first command was"
        text += f" The README's {which} measured again at commit {install['readme_commit']}" + (
            f", load average {again[0]:.1f} at the start." if again else "."
        )
    return text


@table("install-readme", "install.json")
def install_readme(install: dict[str, Any]) -> str:
    r = install["readme_command_1"]
    return (
        f"Measured in a fresh clone with a warm pip cache: {r['venv_mb']} MiB of venv, "
        f"{r['install_s'] / 60:.0f} min to install and {r['run_s']:.0f} s for the first run, "
        "FMU builds included, on a shared 2-core machine "
        "([docs/install.md](docs/install.md): the conditions, and each extra)."
    )


@table("install-tests", "install.json")
def install_tests(install: dict[str, Any]) -> str:
    t = install.get("readme_command_2")
    if t is None:
        return "(not measured: `python tools/measure_install.py --tests`)"
    skipped = [line.split(":")[1].split(" is ")[0].strip() for line in t["summary"][:-1]]
    return (
        f"In that venv the test command took {t['tests_s'] / 60:.0f} min: {t['summary'][-1]}"
        + (f"; the skips are those of {', '.join(skipped)}, not installed" if skipped else "")
        + "."
    )
