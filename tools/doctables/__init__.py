"""The result tables of the documentation, made from the JSON the commands write.

    python tools/doc_tables.py            # rewrite every generated table of the docs
    python tools/doc_tables.py --check    # exit 1, naming the tables, if a page differs
    python tools/doc_tables.py --refresh suite.json [...]   # rerun what writes a source first

No result is typed into a page by hand: each table of docs/*.md that shows results sits between

    <!-- generated: NAME -->
    ...
    <!-- end generated -->

and is written by the function registered as NAME (:data:`TABLES`) from the JSON files of
``docs/data/`` (:data:`SOURCES`: the output of ``hydrocosim suite --json``, ``hydrocosim steps
--json``, ``hydrocosim rotor --json`` and ``benchmarks/run.py --json``, committed). The test
``tests/test_doc_tables.py`` regenerates every table from those files and fails when a page
differs; a slow test reruns the suite and checks the committed records against it.

**Adding a table**: write a function of the loaded sources that returns the Markdown, register
it with ``@table("NAME", "SOURCE", ...)``, put the two marker lines where it goes in a page
(the text between them is replaced) and run this command. A new source is an entry of
:data:`SOURCES`: the command that writes it.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "data"
PAGES = ("README.md", "docs/*.md", "benchmarks/README.md")
"""The pages whose generated tables this command writes."""
BLOCK = re.compile(
    r"(?P<head><!-- generated: (?P<name>[\w.-]+) -->\n)(?P<body>.*?)"
    r"(?P<tail><!-- end generated -->)",
    re.DOTALL,
)


@dataclass(frozen=True)
class Source:
    """A JSON file of docs/data and the command that writes it (``{out}``: the file,
    ``{tmp}``: a scratch folder)."""

    command: tuple[str, ...]
    minutes: float
    """About how long the command takes on a 2-core machine."""


SOURCES: dict[str, Source] = {
    "suite.json": Source(
        ("hydrocosim", "suite", "scenarios/", "--jobs", "2", "--no-plots", "--no-progress",
         "--out", "{tmp}", "--json", "{out}"),
        3,
    ),
    "suite-elastic-f0.json": Source(
        ("hydrocosim", "suite", "scenarios/elastic/closure", "scenarios/elastic/load",
         "--set", "f_p=0", "--jobs", "2", "--no-plots", "--no-progress", "--out", "{tmp}",
         "--json", "{out}"),
        1,
    ),
    "steps-decrease-5.json": Source(
        ("hydrocosim", "steps", "scenarios/load/decrease-5.toml", "--no-plots",
         "--no-progress", "--out", "{tmp}", "--json", "{out}"),
        4,
    ),
    "steps-case-1.1.json": Source(
        ("hydrocosim", "steps", "scenarios/closure/fit5/case-1.1.toml", "--end", "20",
         "--no-plots", "--no-progress", "--out", "{tmp}", "--json", "{out}"),
        2,
    ),
    "rotor-table1.json": Source(
        ("hydrocosim", "rotor", "--no-plots", "--out", "{tmp}", "--json", "{out}"), 0.2
    ),
    "bench.json": Source((sys.executable, "benchmarks/run.py", "--json", "{out}"), 8),
    "install.json": Source(
        (sys.executable, "tools/measure_install.py", "--tests", "--json", "{out}"), 60
    ),
}  # fmt: skip
"""Every source of the tables, and how to make it again (``--refresh``)."""


@dataclass(frozen=True)
class Table:
    name: str
    sources: tuple[str, ...]
    render: Callable[..., str]


TABLES: dict[str, Table] = {}
"""Every generated table by name: a function of its sources (loaded JSON) to Markdown."""


def table(name: str, *sources: str) -> Callable[[Callable[..., str]], Callable[..., str]]:
    """Register ``render(*loaded sources) -> Markdown`` as the table ``name``."""

    def register(render: Callable[..., str]) -> Callable[..., str]:
        unknown = [s for s in sources if s not in SOURCES]
        if unknown:
            raise ValueError(f"table {name}: unknown sources {unknown}")
        TABLES[name] = Table(name, sources, render)
        return render

    return register


# -- formatting -------------------------------------------------------------------------------
def markdown(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def num(v: Any, spec: str = ".3f") -> str:
    """``v`` formatted, blank if missing."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return format(v, spec)


def beside(v: Any, ref: Any, spec: str = ".3f", ref_spec: str = "g") -> str:
    """``value (paper)``, or the value alone where the paper gives none."""
    return num(v, spec) + (f" ({num(ref, ref_spec)})" if ref is not None else "")


def pct(v: Any, spec: str = ".2f") -> str:
    """A fraction as a percentage."""
    return "" if v is None else format(100.0 * v, spec)


def verdict(r: dict[str, Any]) -> str:
    """``pass``, ``fail``, ``pass, marginal`` (passes rounded, fails unrounded), ``-``."""
    v = r.get("guarantee_pass")
    if v is None:
        return "-"
    if v and r.get("guarantee_pass_strict") is False:
        return "pass, marginal"
    return "pass" if v else "fail"


def _case_key(r: dict[str, Any]) -> tuple:
    """Paper cases in their order: ``1.1`` < ``1.10`` by number, load steps decreases first
    (``load-5`` < ``load-7.5`` < ``load-10`` < ``load+5``), anything else by name."""
    case = str(r.get("case", ""))
    try:
        return (0, tuple(int(p) for p in case.split(".")), case)
    except ValueError:
        pass
    found = re.fullmatch(r"(\D*?)([+-])(\d+(?:\.\d+)?)(.*)", case)
    if found:
        name, sign, size, rest = found.groups()
        return (1, (name, sign == "+", float(size), rest), case)
    return (2, (), case)


def pick(records: list[dict[str, Any]], folder: str) -> list[dict[str, Any]]:
    """The records of the scenarios below ``folder`` (a path below scenarios/), in case order."""
    prefix = folder.rstrip("/") + "/"
    return sorted(
        (r for r in records if str(r.get("scenario", "")).startswith(prefix)), key=_case_key
    )


def records(data: Any) -> list[dict[str, Any]]:
    """The records of a ``suite --json`` file."""
    return list(data)


# -- the command -----------------------------------------------------------------------------
def load_sources(names: Iterable[str], data: Path = DATA) -> dict[str, Any]:
    """The JSON of each source named."""
    return {n: json.loads((data / n).read_text()) for n in names}


def render(name: str, data: Path = DATA, loaded: dict[str, Any] | None = None) -> str:
    """The Markdown of table ``name`` from the sources in ``data`` (or those ``loaded``)."""
    t = TABLES[name]
    loaded = loaded if loaded is not None else load_sources(t.sources, data)
    return t.render(*(loaded[s] for s in t.sources)).rstrip("\n") + "\n"


def pages(root: Path = ROOT) -> list[Path]:
    """The pages this command writes into."""
    return sorted(p for pattern in PAGES for p in root.glob(pattern))


def regenerate(text: str, data: Path = DATA, where: str = "") -> str:
    """``text`` with every generated block rewritten; ``KeyError`` for an unknown table."""
    cache: dict[str, Any] = {}

    def one(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in TABLES:
            raise KeyError(f"{where}: no table named {name!r} (tools/doc_tables.py TABLES)")
        need = [s for s in TABLES[name].sources if s not in cache]
        cache.update(load_sources(need, data))
        return m.group("head") + render(name, data, cache) + m.group("tail")

    return BLOCK.sub(one, text)


def used_tables(root: Path = ROOT) -> dict[str, list[Path]]:
    """Each table name and the pages that show it."""
    out: dict[str, list[Path]] = {}
    for page in pages(root):
        for m in BLOCK.finditer(page.read_text()):
            out.setdefault(m.group("name"), []).append(page)
    return out


def check(root: Path = ROOT, data: Path = DATA) -> list[Path]:
    """The pages whose generated tables differ from what the sources give."""
    return [
        p
        for p in pages(root)
        if regenerate(p.read_text(), data, str(p.relative_to(root))) != p.read_text()
    ]


def refresh(names: Sequence[str], data: Path = DATA) -> None:
    """Rerun the commands that write the sources ``names`` (slow: :attr:`Source.minutes`)."""
    for name in names:
        source = SOURCES[name]
        with tempfile.TemporaryDirectory(prefix="doc-tables-") as tmp:
            out = Path(tmp) / name
            argv = [a.format(out=out, tmp=Path(tmp) / "results") for a in source.command]
            if argv[0] == "hydrocosim":  # the command of this interpreter's environment
                command = Path(sys.executable).with_name("hydrocosim")
                argv[0] = str(command) if command.exists() else argv[0]
            print(f"{name}: {' '.join(argv)} (about {source.minutes:g} min)", flush=True)
            done = subprocess.run(argv, cwd=ROOT, check=False)
            if not out.is_file():
                raise SystemExit(f"{name}: the command wrote nothing (exit {done.returncode})")
            (data / name).write_text(out.read_text())


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a page differs")
    parser.add_argument(
        "--refresh", nargs="+", metavar="SOURCE", choices=sorted(SOURCES), help="rerun first"
    )
    args = parser.parse_args(argv)
    if args.refresh:
        refresh(args.refresh)
    if args.check:
        stale = check()
        for p in stale:
            print(f"{p.relative_to(ROOT)}: generated tables differ (python tools/doc_tables.py)")
        return 1 if stale else 0
    for p in pages():
        text = p.read_text()
        new = regenerate(text, where=str(p.relative_to(ROOT)))
        if new != text:
            p.write_text(new)
            print(f"{p.relative_to(ROOT)}: tables rewritten")
    from .figures import FIGURES

    for name, draw in FIGURES.items():
        print(f"{draw(ROOT / 'docs' / 'figures' / name).relative_to(ROOT)}: drawn")
    return 0


from . import paper, speed  # noqa: E402, F401  (each registers its tables)
