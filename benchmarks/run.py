"""hydrocosim benchmarks: one run on this machine, a table on stdout, figures as JSON.

    python benchmarks/run.py [--json FILE] [--quick] [--jobs N] [--no-libcosim] [--no-SECTION]

(a) master overhead per communication step per FMU on trivial FMUs (C and pythonfmu), against
    fmpy's raw call cost and libcosimpy on the same FMUs (benchmarks/overhead.py);
(b) the 60-s load decrease at 10 ms coupling against the monolithic scipy solver at equal
    accuracy (benchmarks/loadstep.py);
(c) the paper suite (``hydrocosim suite scenarios/``), serially and on every core;
(d) peak memory (maximum resident set) of a single run, the monolithic run and the suites;
(e) the study engine: runs per second of a 30-s closure case with 1 and 2 Dask workers and its
    per-run overhead over a bare ``hydrocosim.run`` (benchmarks/studies.py).
(f) the native FMUs: the load step with them against the monolithic solver, its real-time
    factor, and libcosim against our master on the same native FMUs (benchmarks/native.py).

Ratios are of figures measured in this one run. See benchmarks/README.md.

Each group of keys is a :class:`~framework.Section` in the module of its benchmark: a function
that measures (writing its keys into the results), a function that makes its rows of the table,
and its targets. A new group is a new section in :data:`SECTIONS`; ``--no-<name>`` skips it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import loadstep  # noqa: E402
import native_bench  # noqa: E402
import overhead  # noqa: E402
import studies  # noqa: E402
import suite_bench  # noqa: E402
from framework import Context, Row, Section, fmt  # noqa: E402

PACKAGES = ("numpy", "scipy", "pandas", "fmpy", "pythonfmu", "libcosimpy")
REQUIRED_KEYS = (
    "overhead_us_per_fmu_step",
    "libcosim_ratio",
    "loadstep_vs_monolithic_ratio",
    "suite_wall_s",
    "peak_memory_mb",
    "native_loadstep_s",
    "native_vs_monolithic_ratio",
    "native_realtime_factor",
    "native_libcosim_ratio",
    "native_elastic_closure_s",
    "pythonfmu_elastic_closure_s",
    "study_runs_per_s_1",
    "study_runs_per_s_2",
    "study_overhead",
)
"""JSON keys always written (null if not measured)."""


def machine() -> dict[str, Any]:
    """CPU, cores, memory, Python and package versions."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem_gb = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem_gb = round(int(line.split()[1]) / 1024**2, 1)
    except OSError:
        pass
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "usable_cores": len(os.sched_getaffinity(0))
        if hasattr(os, "sched_getaffinity")
        else os.cpu_count(),
        "memory_gb": mem_gb,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "packages": versions,
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
    }


SECTIONS: tuple[Section, ...] = (
    overhead.SECTION,
    loadstep.SECTION,
    suite_bench.SECTION,
    native_bench.SECTION,
    suite_bench.MEMORY,
    studies.SECTION,
)
"""Every group of keys, in the order they are measured and tabled: a new group is a
:class:`~framework.Section` in a module of its own, added here."""


def targets_met(res: dict[str, Any]) -> dict[str, bool | None]:
    """Each target's key: met, not met, or ``None`` where not measured."""
    out: dict[str, bool | None] = {}
    for section in SECTIONS:
        for t in section.targets:
            v = res.get(t.key)
            missing = v is None or (isinstance(v, float) and math.isnan(v))
            out[t.key] = None if missing else bool(t.ok(v))
    return out


def rows_targets(res: dict[str, Any]) -> list[Row]:
    rows: list[Row] = [("targets", "value", "met")]
    for section in SECTIONS:
        for t in section.targets:
            met = res["targets_met"].get(t.key)
            verdict = "n/a" if met is None else ("yes" if met else "NO")
            rows.append((f"  {t.label}", fmt(res.get(t.key)), verdict))
    return rows


def table(res: dict[str, Any]) -> str:
    """The benchmark table (plain text): every section's rows, then the targets."""
    blocks = [r for s in SECTIONS if (r := s.rows(res))]
    rows: list[Row] = []
    for block in [*blocks, rows_targets(res)]:
        if rows:
            rows.append(("", "", ""))
        rows.extend(block)
    width = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = []
    for r in rows:
        if not any(r):
            lines.append("")
            continue
        lines.append(f"{r[0]:<{width[0]}}  {r[1]:>{width[1]}}  {r[2]:>{width[2]}}".rstrip())
    return "\n".join(lines)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="fewer steps and repeats, no suite (a smoke test, not figures)",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="workers of the parallel suite (default: every core)",
    )
    parser.add_argument("--fmus", type=int, default=3, help="trivial FMUs in the ring")
    parser.add_argument("--no-libcosim", action="store_true", help="do not run libcosimpy")
    for section in SECTIONS:
        parser.add_argument(
            f"--no-{section.name}", action="store_true", help=f"skip {section.help}"
        )
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    steps, repeat = (500, 1) if args.quick else (20000, 5)

    from hydrocosim.fmus.build import ensure_fmus

    ensure_fmus()  # built before anything is timed
    res: dict[str, Any] = {k: None for k in REQUIRED_KEYS}  # null where not measured
    res["machine"] = machine()
    res["config"] = {
        "fmus": args.fmus,
        "steps": steps,
        "repeat": repeat,
        "jobs": args.jobs,
        "quick": args.quick,
    }
    m = res["machine"]
    print(f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="hydrocosim_bench_") as tmp:
        ctx = Context(args, res, Path(tmp), steps, repeat)
        for section in SECTIONS:
            if getattr(args, f"no_{section.name.replace('-', '_')}") or (
                args.quick and not section.quick
            ):
                continue
            print(f"{section.help} ...", file=sys.stderr)
            section.measure(ctx)
    res["machine"]["load_average_end"] = os.getloadavg() if hasattr(os, "getloadavg") else None
    res["targets_met"] = targets_met(res)
    print(table(res))
    if args.json:
        args.json.write_text(json.dumps(res, indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
