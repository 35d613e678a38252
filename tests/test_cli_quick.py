"""A quick command line: ``hydrocosim --help`` and ``--version`` load none of the heavy
libraries (numpy, scipy, pandas, matplotlib, fmpy, Dask), and the package's names still import
from ``hydrocosim`` on first use."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import hydrocosim
from hydrocosim.fmus.version import __version__

HEAVY = ("numpy", "scipy", "pandas", "matplotlib", "fmpy", "dask", "pymoo", "pydantic")

PROBE = """
import json, sys
from hydrocosim.cli import main
try:
    main([{arg!r}])
except SystemExit as exc:
    code = exc.code
print(json.dumps({{"code": code, "modules": sorted(sys.modules)}}))
"""


@pytest.mark.parametrize("arg", ["--help", "--version"])
def test_help_and_version_import_no_heavy_library(arg):
    proc = subprocess.run(
        [sys.executable, "-c", PROBE.format(arg=arg)],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    lines = proc.stdout.strip().splitlines()
    result = json.loads(lines[-1])
    assert result["code"] == 0
    loaded = {m.split(".")[0] for m in result["modules"]}
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
    if arg == "--version":
        assert lines[0] == f"hydrocosim {__version__}"
    else:
        assert "sweep" in proc.stdout and "--version" in proc.stdout


def test_every_public_name_imports_from_the_package():
    for name in hydrocosim.__all__:
        assert getattr(hydrocosim, name) is not None, name
    assert set(hydrocosim.__all__) <= set(dir(hydrocosim))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        hydrocosim.nothing  # noqa: B018
    from hydrocosim import Scenario, run
    from hydrocosim.unit.runner import run_scenario
    from hydrocosim.unit.scenario import Scenario as Defined

    assert Scenario is Defined and callable(run) and callable(run_scenario)
