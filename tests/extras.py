"""Tests that need an optional extra of hydrocosim (``pip install '.[NAME]'``).

A test module that needs an extra says so with ``pytestmark = pytest.mark.extra("NAME")``
(or, for one package of it, :func:`importorskip`); without the extra its tests are skipped with
the reason ``needs hydrocosim[NAME]``, and the test summary names each extra that was missing
and how many tests it took (tests/conftest.py). Where every extra is meant to be there
(``.ci/run`` sets ``HYDROCOSIM_REQUIRE_EXTRAS=1``) a missing one fails instead: a skip must
never turn a broken install green.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
from typing import Any

import pytest

EXTRAS: dict[str, tuple[str, ...]] = {
    "crosscheck": ("ross", "rthym_moc"),
    "studies": ("dask", "distributed", "pymoo", "tomli_w"),
    "interop": ("pythonfmu3", "libcosimpy", "ecospy", "fmu_manipulation_toolbox"),
}
"""The import names each extra of pyproject.toml provides (the ones its tests use)."""
REASON = "needs hydrocosim[{extra}] (pip install '.[{extra}]'): {missing} not installed"
"""Skip reason; tests/conftest.py counts the skips by the extra named in it."""
STRICT = "HYDROCOSIM_REQUIRE_EXTRAS"
"""Environment variable: set to 1, a missing extra fails instead of skipping (CI)."""


def skipped_by_extra(reasons: list[str]) -> dict[str, int]:
    """How many of the skips with these ``reasons`` each missing extra caused."""
    import re

    counts: dict[str, int] = {}
    for reason in reasons:
        found = re.search(r"needs hydrocosim\[(\w+)\]", reason)
        if found:
            counts[found.group(1)] = counts.get(found.group(1), 0) + 1
    return counts


def summary_lines(reasons: list[str]) -> list[str]:
    """The lines the test summary ends with: each missing extra, its skips, how to install it."""
    return [
        f"SKIPPED {n}: hydrocosim[{extra}] is not installed (pip install '.[{extra}]' runs them)"
        for extra, n in sorted(skipped_by_extra(reasons).items())
    ]


def missing(extra: str) -> list[str]:
    """The packages of ``extra`` that cannot be found."""
    return [name for name in EXTRAS[extra] if importlib.util.find_spec(name) is None]


def absent_reason(extra: str, packages: list[str]) -> str:
    """The skip reason for ``extra`` lacking ``packages``; fails under :data:`STRICT`."""
    reason = REASON.format(extra=extra, missing=", ".join(packages))
    if os.environ.get(STRICT) == "1":
        pytest.fail(f"{reason}; {STRICT}=1 says every extra is installed", pytrace=False)
    return reason


def importorskip(module: str, extra: str) -> Any:
    """``pytest.importorskip(module)`` for a package of ``extra``, with :data:`REASON` (failing
    under :data:`STRICT`); at the top of a module it skips the module."""
    if importlib.util.find_spec(module.split(".")[0]) is None:
        pytest.skip(absent_reason(extra, [module]), allow_module_level=True)
    return importlib.import_module(module)
