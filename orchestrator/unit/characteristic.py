"""The characteristic turbine of a scenario: its table, read and checked before any FMU
starts, and the FMUs built with it (docs/characteristic.md).

``[fmus] turbine = "characteristic"`` with ``[turbine] characteristic = "FILE.csv"``: the
file (relative to the scenario file) is read and checked by
:func:`hydrocosim.fmus.physics.suter_file.read_table`; a malformed table is a
:class:`ScenarioError` naming the file, the row and the column (exit 2). The FMUs of the
PenstockTurbine block carry the table, written in its canonical form, in their ``resources/``
and are built on demand, keyed by a hash of that text.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ModelError, ScenarioError
from .scenario import Scenario

#: The comment line of the table in an FMU's resources (the same for every table, so that the
#: key is the numbers alone).
RESOURCE_COMMENT = "Suter characteristic of the turbine (hydrocosim; docs/characteristic.md)"


def table_path(scenario: Scenario, scenario_file: Path | None) -> Path:
    """The table file of a characteristic scenario, relative to the scenario file (or the
    current folder for a scenario built in code)."""
    name = scenario.turbine.characteristic
    assert name is not None  # the scenario's validation requires it
    path = Path(name)
    base = scenario_file.parent if scenario_file is not None else Path.cwd()
    return path if path.is_absolute() else (base / path).resolve()


def characteristic_text(scenario: Scenario, scenario_file: Path | None) -> str:
    """The scenario's table, read and checked, as the canonical text the FMUs carry."""
    from hydrocosim.fmus.physics.suter_file import (
        CharacteristicTableError,
        read_table,
        table_text,
    )

    path = table_path(scenario, scenario_file)
    file = str(scenario_file) if scenario_file is not None else "<scenario>"
    if not path.is_file():
        what = "is not a file" if path.exists() else "does not exist"
        raise ScenarioError(
            file, "turbine.characteristic", f"expected a characteristic table (CSV), {path} {what}"
        )
    try:
        table = read_table(path)
    except CharacteristicTableError as exc:
        raise ScenarioError(exc.file, exc.field, exc.expected) from None
    except OSError as exc:
        raise ScenarioError(file, "turbine.characteristic", f"cannot read {path}: {exc}") from None
    return table_text(table, [RESOURCE_COMMENT])


def characteristic_fmus(table_text: str, kind: str, fmi_version: int = 2) -> dict[str, Path]:
    """The FMUs of ``kind`` (pythonfmu, native) with the table, by model name, built first if
    missing or stale."""
    if kind == "pythonfmu":
        from hydrocosim.fmus.build import ensure_characteristic_fmus

        return ensure_characteristic_fmus(table_text, fmi_version)
    if kind == "native":
        from hydrocosim.fmus.native.build import (
            NativeBuildError,
            ensure_characteristic_native_fmus,
        )

        try:
            return ensure_characteristic_native_fmus(table_text, fmi_version)
        except NativeBuildError as exc:
            raise ModelError(f"cannot build the native FMUs: {exc}") from None
    raise ValueError(f"unknown FMU kind {kind!r}; expected 'pythonfmu' or 'native'")
