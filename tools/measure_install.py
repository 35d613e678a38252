"""Measure what installing hydrocosim costs: the size and time of a fresh venv per extra, and the
README's first command as a newcomer runs it.

    python tools/measure_install.py --json docs/data/install.json [--tests]   # 15 min (+40)

Clones the repository's committed state (``git clone`` of this checkout) into a temporary
folder, then for each spec of :data:`SPECS` makes a fresh venv there, times
``pip install SPEC`` and measures the venv's size; and runs the README's command 1 exactly
(the venv, ``pip install ".[test]"``, ``hydrocosim run`` of case 1.1 with an empty FMU cache),
timing the install and the run apart. pip's cache is whatever the machine has (say so when
quoting the times: a warm cache saves the downloads, not the unpacking). The tables of
docs/install.md and the README's figures are made from the JSON (tools/doc_tables.py).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPECS = (
    ".",
    ".[test]",
    ".[studies]",
    ".[interop]",
    ".[crosscheck]",
    ".[bench]",
    ".[dev]",
    ".[all]",
)
"""What is measured, each in a fresh venv."""


def folder_mb(path: Path) -> float:
    """Disk use of a folder tree [MiB], as ``du -sm`` counts it (allocated blocks)."""
    total = 0
    for dirpath, dirs, files in os.walk(path):
        for name in (*dirs, *files):
            st = os.lstat(os.path.join(dirpath, name))
            total += st.st_blocks * 512
    return total / 2**20


def timed(argv: list[str], cwd: Path, env: dict[str, str] | None = None) -> tuple[float, int]:
    """Wall time [s] and exit status of a command."""
    t0 = time.perf_counter()
    done = subprocess.run(argv, cwd=cwd, env=env, stdout=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t0, done.returncode


def venv(where: Path) -> Path:
    """A fresh venv (its own pip, as ``python3 -m venv`` gives it); returns its python."""
    shutil.rmtree(where, ignore_errors=True)
    subprocess.run([sys.executable, "-m", "venv", str(where)], check=True)
    return where / "bin" / "python"


def measure(clone: Path, spec: str) -> dict[str, object]:
    where = clone.parent / "venv"
    python = venv(where)
    empty = folder_mb(where)
    seconds, code = timed([str(python), "-m", "pip", "install", "-q", spec], clone)
    return {
        "spec": spec,
        "install_s": round(seconds, 1),
        "venv_mb": round(folder_mb(where)),
        "empty_venv_mb": round(empty),
        "exit": code,
    }


def readme_command(clone: Path) -> dict[str, object]:
    """The README's command 1, with an empty FMU cache: install and run timed apart."""
    where = clone / ".venv"
    python = venv(where)
    install_s, code = timed([str(python), "-m", "pip", "install", "-q", ".[test]"], clone)
    env = dict(os.environ, HYDROCOSIM_FMU_DIR=str(clone.parent / "fmu-cache"), MPLBACKEND="Agg")
    case = "scenarios/closure/fit5/case-1.1.toml"
    run_s, run_code = timed([str(where / "bin" / "hydrocosim"), "run", case], clone, env)
    pip = subprocess.run(
        [str(python), "-m", "pip", "--version"], capture_output=True, text=True, check=False
    ).stdout.split()[1]
    return {
        "install_s": round(install_s, 1),
        "run_s": round(run_s, 1),
        "venv_mb": round(folder_mb(where)),
        "exit": code or run_code,
        "pip": pip,
    }


def readme_tests(clone: Path) -> dict[str, object]:
    """The README's command 2 in the venv of command 1: its time and the summary's last lines
    (what passed, what the missing extras skipped)."""
    python = clone / ".venv" / "bin" / "python"
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("HYDROCOSIM_FMU_DIR", None)
    env.pop("HYDROCOSIM_REQUIRE_EXTRAS", None)
    t0 = time.perf_counter()
    done = subprocess.run(
        [str(python), "-m", "pytest", "-q"], cwd=clone, env=env, capture_output=True, text=True
    )
    lines = [x for x in done.stdout.splitlines() if x.strip()]
    return {
        "tests_s": round(time.perf_counter() - t0, 1),
        "exit": done.returncode,
        "summary": [x for x in lines if x.startswith("SKIPPED ")] + lines[-1:],
    }


def readme_only(path: Path) -> int:
    """The README's commands 1 and 2 in a fresh clone of HEAD, written into ``path`` (the
    extras measured before are kept, with their own commit)."""
    results = json.loads(path.read_text()) if path.exists() else {"extras": []}
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    with tempfile.TemporaryDirectory(prefix="hydrocosim-install-") as tmp:
        clone = Path(tmp) / "hydrocosim"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        load = os.getloadavg() if hasattr(os, "getloadavg") else None
        results["readme_commit"] = commit
        results["readme_load_average_at_start"] = load
        results["readme_command_1"] = readme_command(clone)
        print(f"README command 1: {results['readme_command_1']}", flush=True)
        results["readme_command_2"] = readme_tests(clone)
        print(f"README command 2: {results['readme_command_2']}", flush=True)
    path.write_text(json.dumps(results, indent=2) + "\n")
    print(f"written to {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", required=True, metavar="FILE")
    parser.add_argument(
        "--tests", action="store_true", help="also run the README's test command (30+ min)"
    )
    parser.add_argument(
        "--readme-only",
        action="store_true",
        help="only the README's two commands, into FILE's readme keys (its extras kept)",
    )
    args = parser.parse_args(argv)
    if args.readme_only:
        return readme_only(Path(args.json))
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    with tempfile.TemporaryDirectory(prefix="hydrocosim-install-") as tmp:
        clone = Path(tmp) / "hydrocosim"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        load = os.getloadavg() if hasattr(os, "getloadavg") else None
        results = {
            "commit": commit,
            "python": platform.python_version(),
            "cores": os.cpu_count(),
            "load_average_at_start": load,
            "readme_command_1": readme_command(clone),
            "extras": [],
        }
        if args.tests:
            results["readme_command_2"] = readme_tests(clone)
        for spec in SPECS:
            print(f"pip install {spec} ...", flush=True)
            results["extras"].append(measure(clone, spec))
        results["load_average_at_end"] = os.getloadavg() if hasattr(os, "getloadavg") else None
    Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    print(f"written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
