"""Small typed records of what the master needs from an FMU's model description.

Built from :func:`fmpy.read_model_description` for real FMUs, or directly for mock simulators.
"""

from __future__ import annotations

import stat
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fmpy import read_model_description

from ..errors import ModelError

MAX_MODEL_DESCRIPTION_BYTES = 64 << 20
"""Largest ``modelDescription.xml`` read into memory (64 MiB)."""
MAX_FMU_UNPACKED_BYTES = 8 << 30
"""Largest total an FMU may unpack to (8 GiB): more is a decompression bomb."""

REAL_TYPES = frozenset({"Real", "Float64", "Float32"})
"""fmpy type names of real-valued variables (FMI 2.0 ``Real``, FMI 3.0 ``Float64/32``)."""


@dataclass(frozen=True)
class VariableInfo:
    """One model variable as seen by the master."""

    name: str
    """Variable name, e.g. ``x``."""
    value_reference: int
    """FMI value reference (connect by name, never by number)."""
    causality: str
    """``input``, ``output``, ``parameter``, ``local``, ..."""
    type: str
    """fmpy type name: ``Real``/``Float64``, ``Integer``, ``Boolean``, ``String``, ..."""
    unit: str | None = None
    """Declared unit (own or via the declared type), ``None`` if none."""
    variability: str | None = None
    """``fixed``, ``tunable``, ``continuous``, ..."""
    start: str | None = None
    """Start value as written in the model description (text), if any."""
    shape: tuple[int, ...] = ()
    """Dimensions of an FMI 3.0 array variable; ``()`` for a scalar."""

    @property
    def is_real(self) -> bool:
        """True for real-valued variables."""
        return self.type in REAL_TYPES


@dataclass(frozen=True)
class ModelInfo:
    """What the master knows of one FMU: version, identifier and variables by name."""

    model_name: str
    """``modelName`` of the model description."""
    fmi_version: str
    """``"2.0"`` or ``"3.0"``."""
    variables: dict[str, VariableInfo] = field(default_factory=dict)
    """Variables by name."""
    model_identifier: str = ""
    """Co-simulation model identifier (name of the shared library)."""
    guid: str = ""
    """GUID (FMI 2.0) or instantiation token (FMI 3.0)."""
    version: str | None = None
    """The model's own ``version`` attribute, if any."""
    generation_tool: str | None = None
    """``generationTool`` attribute, if any."""
    dependencies: dict[str, tuple[str, ...] | None] = field(default_factory=dict)
    """Output name -> the inputs it depends on directly, as ModelStructure declares them
    (FMI 2.0 ``Outputs/Unknown``, FMI 3.0 ``Output``): ``()`` for an output of the states
    alone, ``None`` where the attribute is absent (FMI: it then depends on every input). An
    output not listed here is treated as ``None``."""

    def names(self, causality: str) -> list[str]:
        """Names of the variables of a causality, in model-description order."""
        return [v.name for v in self.variables.values() if v.causality == causality]

    def require(self, name: str, block: str) -> VariableInfo:
        """The variable ``name``, or :class:`ModelError` naming the block and the choices."""
        try:
            return self.variables[name]
        except KeyError:
            raise ModelError(
                f"block {block} has no variable {name!r}; it has {', '.join(self.variables)}"
            ) from None

    def element(self, name: str) -> tuple[VariableInfo, int] | None:
        """``a[i]`` of an FMI 3.0 array ``a`` (one dimension): the array and the 0-based index
        of the element, as the structured naming convention (and an FMI 2.0 FMU's indexed
        scalars) name it; ``None`` if ``name`` is no such element."""
        base, sep, rest = name.partition("[")
        array = self.variables.get(base)
        if not sep or array is None or len(array.shape) != 1 or not rest.endswith("]"):
            return None
        try:
            index = int(rest[:-1]) - 1
        except ValueError:
            return None
        return (array, index) if 0 <= index < array.shape[0] else None

    def has(self, name: str) -> bool:
        """True if ``name`` is a variable or an element of an array variable."""
        return name in self.variables or self.element(name) is not None


FMI2_SETTERS = {"Real": "setReal", "Integer": "setInteger", "Enumeration": "setInteger"}
"""fmpy's FMI 2.0 setter of each type (``set<Type>`` for the others)."""
FMI3_SETTERS = {"Enumeration": "setInt64"}
"""fmpy's FMI 3.0 setter of each type where it is not ``set<Type>`` (an Enumeration is an
Int64 to the FMI 3.0 functions)."""


def parameter_calls(
    model: ModelInfo, parameters: Mapping[str, Any], block: str
) -> list[tuple[str, list[int], list[Any], list[str]]]:
    """The set calls that give ``parameters`` (name -> value) to an FMU of ``model``: (fmpy
    setter, value references, values, parameter names) per type. An FMI 3.0 array takes a
    sequence, or its elements by name (``a[2]``: the others keep their start values); it is
    set whole. :class:`ModelError` for a name the FMU does not have."""
    fmi3 = model.fmi_version.startswith("3.")
    calls: dict[str, tuple[str, list[int], list[Any], list[str]]] = {}
    arrays: dict[str, list[float]] = {}

    def add(var: VariableInfo, value: Any, name: str) -> None:
        setter = (
            FMI3_SETTERS.get(var.type, f"set{var.type}")
            if fmi3
            else FMI2_SETTERS.get(var.type, f"set{var.type}")
        )
        call = calls.setdefault(setter, (setter, [], [], []))
        call[1].append(var.value_reference)
        call[2].append(value)
        call[3].append(name)

    for name, value in parameters.items():
        found = model.element(name) if name not in model.variables else None
        var = found[0] if found else model.require(name, block)
        if not var.shape:
            add(var, value, name)
            continue
        if var.name not in arrays:
            arrays[var.name] = [float(x) for x in (var.start or "").split()] or [0.0] * var.shape[0]
        if found:
            arrays[var.name][found[1]] = float(value)
        else:
            arrays[var.name][:] = [float(x) for x in value]
    for name, values in arrays.items():
        var = model.variables[name]
        setter = FMI3_SETTERS.get(var.type, f"set{var.type}")
        call = calls.setdefault(f"{setter} {name}", (setter, [var.value_reference], [], [name]))
        call[2].extend(values)
    return list(calls.values())


def _unit_of(variable) -> str | None:
    if variable.unit:
        return str(variable.unit)
    declared = getattr(variable, "declaredType", None)
    if declared is not None and declared.unit:
        return str(declared.unit)
    return None


def read_model_info(path: Path) -> ModelInfo:
    """Read the model description of the FMU at ``path``.

    Raises :class:`ModelError` if the file is missing, unreadable or not a co-simulation FMU.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"FMU file {path} does not exist")
    check_fmu_archive(path)
    try:
        md = read_model_description(str(path))
    except Exception as exc:  # fmpy raises plain exceptions for broken files
        raise ModelError(f"cannot read the model description of {path}: {exc}") from exc
    if md.coSimulation is None:
        raise ModelError(f"{path} is not a co-simulation FMU (no <CoSimulation> element)")
    if md.fmiVersion not in ("2.0",) and not str(md.fmiVersion).startswith("3."):
        raise ModelError(
            f"{path}: FMI version {md.fmiVersion} is not supported; expected 2.0 or 3.x"
        )
    variables = {
        v.name: VariableInfo(
            name=v.name,
            value_reference=int(v.valueReference),
            causality=str(v.causality),
            type=str(v.type),
            unit=_unit_of(v),
            variability=v.variability,
            start=v.start,
            shape=tuple(getattr(v, "shape", ()) or ()),
        )
        for v in md.modelVariables
    }
    return ModelInfo(
        dependencies=_output_dependencies(md),
        model_name=str(md.modelName),
        fmi_version=str(md.fmiVersion),
        variables=variables,
        model_identifier=str(md.coSimulation.modelIdentifier),
        guid=str(md.guid),
        version=md.version,
        generation_tool=md.generationTool,
    )


def _output_dependencies(md) -> dict[str, tuple[str, ...] | None]:
    """The outputs' declared direct dependencies on inputs (fmpy's ``outputs``: dependencies
    ``None`` where the attribute is absent; those on other variables, states or parameters,
    are no direct feedthrough between blocks and are left out)."""
    out: dict[str, tuple[str, ...] | None] = {}
    for unknown in md.outputs:
        deps = unknown.dependencies
        out[str(unknown.variable.name)] = (
            None
            if deps is None
            else tuple(str(v.name) for v in deps if str(v.causality) == "input")
        )
    return out


def check_fmu_archive(path: Path) -> list[str]:
    """The member names of the FMU at ``path``, after checking, before anything is read or
    unpacked, that it is a regular zip file with a ``modelDescription.xml`` of at most
    :data:`MAX_MODEL_DESCRIPTION_BYTES` and unpacks to at most :data:`MAX_FMU_UNPACKED_BYTES`
    (:class:`ModelError` otherwise)."""
    path = Path(path)
    try:
        if not stat.S_ISREG(path.stat().st_mode):
            raise ModelError(f"FMU {path} is not a regular file")
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
    except zipfile.BadZipFile as exc:
        raise ModelError(
            f"cannot read the model description of {path}: not a zip archive ({exc})"
        ) from None
    except OSError as exc:
        raise ModelError(f"cannot read the FMU {path}: {exc}") from None
    sizes = {i.filename: i.file_size for i in infos}
    if "modelDescription.xml" not in sizes:
        raise ModelError(
            f"cannot read the model description of {path}: it has no modelDescription.xml"
        )
    if sizes["modelDescription.xml"] > MAX_MODEL_DESCRIPTION_BYTES:
        raise ModelError(
            f"FMU {path}: modelDescription.xml is {sizes['modelDescription.xml']} bytes; "
            f"expected at most {MAX_MODEL_DESCRIPTION_BYTES}"
        )
    total = sum(sizes.values())
    if total > MAX_FMU_UNPACKED_BYTES:
        raise ModelError(
            f"FMU {path} unpacks to {total} bytes; expected at most {MAX_FMU_UNPACKED_BYTES} "
            "(a decompression bomb?)"
        )
    return list(sizes)


def binary_member(model: ModelInfo) -> str:
    """The member of the FMU that holds its shared library for this platform, as fmpy loads
    it: ``binaries/<platform>/<modelIdentifier><extension>``."""
    import fmpy

    platform = fmpy.platform_tuple if model.fmi_version.startswith("3.") else fmpy.platform
    return f"binaries/{platform}/{model.model_identifier}{fmpy.sharedLibraryExtension}"
