"""Where a run's results go and whose they are: one rule for ``run`` and ``suite``.

A scenario file is named by its path below the nearest enclosing folder called ``scenarios``
(:func:`scenario_name`: ``closure/fit5/case-1.1.toml``), and its results go to that path
without ``.toml`` under the results root (:func:`default_out_dir`). A result folder belongs to
the scenario's name, case and the SHA-256 of its content (:func:`run_owner`,
:func:`scenario_digest`), compared by :class:`~hydrocosim.results.ResultFolder`; the overrides
of a run do not move its folder and are recorded in its metadata (:func:`override_record`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .scenario import Scenario, ScenarioLike, origins_of

TABLES_FOLDER = "suite"
"""Sub-folder of the results root with the suite's tables and figures."""

SCENARIOS_FOLDER = "scenarios"
"""A scenario's results path starts below the nearest enclosing folder of this name."""


def default_out_dir(
    scenario: Scenario,
    scenario_file: Path | None,
    root: Path = Path("results"),
    scenario_root: Path | None = None,
    monolithic: bool = False,
) -> Path:
    """Where a run's results go unless told: ``root`` / the scenario's name
    (:func:`scenario_name`) without ``.toml``, the same for ``run`` and ``suite``
    (``scenarios/closure/fit5/case-1.1.toml`` -> ``results/closure/fit5/case-1.1``); for a
    scenario built in code its case, made safe for a folder name. With the elastic waterway
    the folder ends in ``-elastic``, with the monolithic solver in ``-monolithic``, so that
    such a run of one file does not replace the other's results."""
    if scenario_file is not None:
        rel = Path(scenario_name(scenario_file, scenario_root) or Path(scenario_file).name)
        rel = rel.with_name(Path(rel.name).stem)
    else:
        case = scenario.scenario.case
        rel = Path("".join(c if c.isalnum() or c in "-_.+" else "_" for c in case))
    leaf = rel.name
    if scenario.fmus.waterway == "elastic" and not leaf.endswith("-elastic"):
        leaf += "-elastic"
    if monolithic:
        leaf += "-monolithic"
    return Path(root) / rel.with_name(leaf)


def run_owner(
    scenario: Scenario, scenario_name: str | None, digest: str | None = None
) -> dict[str, Any]:
    """What a run's output folder holds, compared with what a later run would put there: the
    scenario's name (its path below the scenarios root, :func:`scenario_name`), its case and
    the digest of its content (:func:`scenario_digest`)."""
    return {"scenario": scenario_name, "case": scenario.scenario.case, "sha256": digest}


def scenario_digest(scenario: ScenarioLike) -> str:
    """The SHA-256 of a scenario's content: the bytes of its file, or for a scenario built in
    code its fields (before any overrides, which the result metadata records instead)."""
    import hashlib
    import json

    if isinstance(scenario, Scenario):
        data = json.dumps(scenario.model_dump(mode="json"), sort_keys=True).encode()
    else:
        try:
            data = Path(scenario).read_bytes()
        except OSError:  # unreadable: load_scenario says why
            data = b""
    return hashlib.sha256(data).hexdigest()


def scenarios_anchor(scenario_file: Path | str) -> Path | None:
    """The nearest folder named ``scenarios`` (:data:`SCENARIOS_FOLDER`) that holds the
    file, or None."""
    for parent in Path(scenario_file).resolve().parents:
        if parent.name == SCENARIOS_FOLDER:
            return parent
    return None


def scenario_name(scenario_file: Path | str | None, root: Path | None = None) -> str | None:
    """How result files name the scenario, and where its results go: its path below the
    nearest enclosing folder named ``scenarios`` (``closure/fit5/case-1.1.toml``); for a file
    outside any, its path below ``root`` (the folder a suite was given), else its file name.
    Never the path as typed (identical runs give identical files wherever they were started
    from)."""
    if scenario_file is None:
        return None
    path = Path(scenario_file).resolve()
    for base in (scenarios_anchor(path), Path(root).resolve() if root is not None else None):
        if base is not None:
            try:
                return path.relative_to(base).as_posix()
            except ValueError:
                pass
    return path.name


def override_record(overrides: Mapping[str, Any] | None) -> dict[str, dict[str, Any]]:
    """The overrides of a run as the result metadata keeps them: per dotted field, the value
    and where it was given (``command line --set T_w``, ``keyword argument T_w``)."""
    origins = origins_of(overrides)
    out = {}
    for key, value in (overrides or {}).items():
        where = origins.get(key)
        out[key] = {"value": value, "from": " ".join(where) if where else "overrides"}
    return out
