"""Which FMU file each block of a scenario runs: the scenario's ``[fmus]`` table resolved to
paths, building the FMUs of a kind on demand.

A block runs, in this order of precedence: the FMU file its ``[fmus]`` entry names (relative to
the scenario file); an FMU the caller hands over (``fmu_paths``, e.g. a test's own build); the
FMU hydrocosim builds of the block's kind (its entry, else ``[fmus] kind``) and FMI version,
built into the per-user cache when missing or stale. The PenstockTurbine block runs the model
``ElasticPenstockTurbine`` when ``waterway = "elastic"``, and with ``turbine =
"characteristic"`` the FMU of that model built with the scenario's table (unless its entry
names a file).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Mapping
from pathlib import Path

from ..errors import HydrocosimError, ModelError, ScenarioError
from ..phases import BUILD_FMUS, phase
from .characteristic import characteristic_fmus, characteristic_text
from .interface import BLOCKS, PENSTOCK_TURBINE
from .scenario import Scenario

ELASTIC_PENSTOCK_TURBINE = "ElasticPenstockTurbine"
"""Model of the PenstockTurbine block with the elastic penstock (``waterway = "elastic"``)."""


def block_model(block: str, waterway: str = "rigid") -> str:
    """The model (FMU name) a block runs: the block's own name, or ``ElasticPenstockTurbine``
    for PenstockTurbine with the elastic waterway."""
    if block == PENSTOCK_TURBINE and waterway == "elastic":
        return ELASTIC_PENSTOCK_TURBINE
    return block


def built_fmus(kind: str, fmi_version: int = 2) -> dict[str, Path]:
    """The FMUs hydrocosim builds of ``kind`` (``pythonfmu`` or ``native``), by model name,
    built from the installed sources first if missing or stale."""

    def building(folder: Path) -> contextlib.AbstractContextManager[object]:
        return phase(
            BUILD_FMUS,
            f"building the {'native (C)' if kind == 'native' else kind} FMUs (FMI {fmi_version}) "
            f"from the sources into {folder}: about 15 s, once for this version",
        )

    if kind == "pythonfmu":
        from hydrocosim.fmus.build import ensure_fmus

        built = ensure_fmus(fmi_version=fmi_version, building=building)
        return {k: Path(v) for k, v in built.items()}
    if kind == "native":
        from hydrocosim.fmus.native.build import NativeBuildError, ensure_native_fmus

        try:
            built = ensure_native_fmus(fmi_version=fmi_version, building=building)
        except NativeBuildError as exc:
            raise ModelError(f"cannot build the native FMUs: {exc}") from None
        return {k: Path(v) for k, v in built.items()}
    raise ValueError(f"unknown FMU kind {kind!r}; expected 'pythonfmu' or 'native'")


def needed_builds(scenario: Scenario) -> set[tuple[str, int]]:
    """The (kind, FMI version) pairs of built FMUs the scenario runs."""
    f = scenario.fmus
    kinds = {f.kind_of(b) for b in BLOCKS}
    return {(k, f.fmi) for k in kinds if k is not None}


def prepare(scenarios: Iterable[Scenario], files: Iterable[Path | None] | None = None) -> None:
    """Build, once, every kind of FMU the scenarios run (before worker processes start), and
    with their ``files`` (the scenario files, in order) the FMUs of their characteristic
    tables. A kind or a table that cannot be built is left to the runs that need it to
    report."""
    chosen = list(scenarios)
    pairs: set[tuple[str, int]] = set()
    for s in chosen:
        pairs |= needed_builds(s)
    for kind, fmi in sorted(pairs):
        with contextlib.suppress(HydrocosimError):
            built_fmus(kind, fmi)
    for s, file in zip(chosen, files if files is not None else [], strict=False):
        chosen_kind = s.fmus.kind_of(PENSTOCK_TURBINE)
        if s.fmus.turbine == "characteristic" and chosen_kind is not None:
            with contextlib.suppress(HydrocosimError):
                characteristic_fmus(characteristic_text(s, file), chosen_kind, s.fmus.fmi)


def resolve_fmu_paths(
    scenario: Scenario,
    scenario_file: Path | None,
    fmu_paths: Mapping[str, Path] | None = None,
) -> dict[str, Path]:
    """The FMU file of every block (see the module docstring for the precedence).

    A ``[fmus]`` file that does not exist is a :class:`ScenarioError` on its field; a model
    that the chosen kind does not provide is a :class:`ModelError`.
    """
    file = str(scenario_file) if scenario_file is not None else "<scenario>"
    base = scenario_file.parent if scenario_file is not None else Path.cwd()
    f = scenario.fmus
    paths: dict[str, Path] = {}
    for block, rel in f.files().items():
        p = Path(rel)
        p = p if p.is_absolute() else (base / p).resolve()
        if not p.is_file():
            what = "is not a file" if p.exists() else "does not exist"
            raise ScenarioError(
                file,
                f"fmus.{block}",
                f"expected a kind (pythonfmu, native) or an existing FMU file, {p} {what}",
            )
        paths[block] = p
    built: dict[str, dict[str, Path]] = {}
    if f.turbine == "characteristic" and PENSTOCK_TURBINE not in paths:
        # the block runs the FMU built with the table (checked here, before any FMU starts)
        text = characteristic_text(scenario, scenario_file)
        kind = f.kind_of(PENSTOCK_TURBINE)
        assert kind is not None
        model = block_model(PENSTOCK_TURBINE, f.waterway)
        paths[PENSTOCK_TURBINE] = characteristic_fmus(text, kind, f.fmi)[model]
    for block in BLOCKS:
        if block in paths:
            continue
        model = block_model(block, f.waterway)
        if fmu_paths is not None and (model in fmu_paths or block in fmu_paths):
            # a build's dict is keyed by model name (ElasticPenstockTurbine for the elastic
            # waterway), a caller's own by block
            paths[block] = Path(fmu_paths[model if model in fmu_paths else block])
            continue
        kind = f.kind_of(block)
        assert kind is not None
        if kind not in built:
            built[kind] = built_fmus(kind, f.fmi)
        if model not in built[kind]:
            raise ModelError(
                f"{file}: fmus: the {kind} FMUs (FMI {f.fmi}) have no {model} model "
                f"(they have {', '.join(sorted(built[kind]))})"
            )
        paths[block] = built[kind][model]
    return paths
