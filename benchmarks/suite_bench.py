"""(c) The paper suite, ``hydrocosim suite scenarios/``, in a fresh process, serially and on
every core (plots included, as the command does by default); and (d) the peak memory of the
processes measured by the sections before it."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from framework import CLI, ROOT, Context, Row, Section, Target, fmt, peak_rss


def suite(jobs: int, out: Path) -> dict[str, Any]:
    """``hydrocosim suite scenarios/ --jobs N`` in a fresh process (plots included)."""
    cmd = [
        sys.executable,
        "-c",
        CLI,
        "suite",
        str(ROOT / "scenarios"),
        "--out",
        str(out),
        "--jobs",
        str(jobs),
        "--no-progress",
    ]
    result = peak_rss(cmd)
    result["cases"] = len(list((ROOT / "scenarios").rglob("*.toml")))
    return result


# -- (c) the suite, serially and on every core ----------------------------------------------------
def measure_suite(ctx: Context) -> None:
    res, args = ctx.res, ctx.args
    print("(c) suite, serial ...", file=sys.stderr)
    res["suite_serial"] = suite(1, ctx.tmp / "suite1")
    print(f"(c) suite, --jobs {args.jobs} ...", file=sys.stderr)
    res["suite_parallel"] = suite(args.jobs, ctx.tmp / "suiteN")
    res["suite_wall_s"] = res["suite_parallel"]["wall_s"]
    res["suite_serial_wall_s"] = res["suite_serial"]["wall_s"]


def rows_suite(res: dict[str, Any]) -> list[Row]:
    s1, sn = res.get("suite_serial"), res.get("suite_parallel")
    if not (s1 or sn):
        return []
    cases = (s1 or sn)["cases"]
    rows: list[Row] = [
        (f"(c) hydrocosim suite scenarios/ ({cases} cases, plots)", "wall [s]", "peak RSS [MB]")
    ]
    if s1:
        rows.append(("  --jobs 1", fmt(s1["wall_s"]), fmt(s1["peak_rss_mb"])))
    if sn:
        rows.append(
            (f"  --jobs {res['config']['jobs']}", fmt(sn["wall_s"]), fmt(sn["peak_rss_mb"]))
        )
    if s1 and sn:
        rows.append(("  speed-up", fmt(s1["wall_s"] / sn["wall_s"]), ""))
    return rows


SECTION = Section(
    "suite",
    "(c) the suite, serial and parallel",
    measure_suite,
    rows_suite,
    (Target("suite <= 30 s on every core", "suite_wall_s", lambda v: v <= 30.0),),
    quick=False,
)


# -- (d) peak memory of the processes measured above ---------------------------------------------
def measure_memory(ctx: Context) -> None:
    res = ctx.res
    rss = [
        r["peak_rss_mb"]
        for k in ("cold_run", "cold_monolithic", "suite_serial", "suite_parallel")
        if (r := res.get(k))
    ]
    res["peak_memory_mb"] = res["cold_run"]["peak_rss_mb"] if res.get("cold_run") else None
    res["peak_memory_mb_max"] = max(rss) if rss else None


def rows_memory(res: dict[str, Any]) -> list[Row]:
    rows: list[Row] = [("(d) peak memory (max RSS of the process) [MB]", "", "")]
    for label, key in (
        ("hydrocosim run decrease-5 --no-plots", "cold_run"),
        ("hydrocosim run decrease-5 --monolithic --no-plots", "cold_monolithic"),
    ):
        if res.get(key):
            rows.append((f"  {label}", fmt(res[key]["peak_rss_mb"]), ""))
    return rows


MEMORY = Section("memory", "(d) peak memory", measure_memory, rows_memory)
