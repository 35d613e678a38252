"""The generated files of a native FMU: ``modelDescription.xml`` (FMI 2.0 or 3.0), the C
header ``config.h`` (value references, start values, ranges) and, for FMI 3.0, the source
FMU's ``buildDescription.xml``.

Everything comes from the parameter catalogue (``fmus/physics/parameters.toml``) and the one
interface definition (:mod:`hydrocosim.fmus.interface`) that the pythonfmu shells register, so
names, value references, units, descriptions and defaults cannot drift between the kinds of
FMU of a block. The FMI 2.0 output start values (pythonfmu declares outputs ``initial="exact"``
with the value read after instantiation) are read from the same shell core the pythonfmu FMU
runs (:func:`output_start_values`).

The instantiation token (GUID) is a UUID 5 of the model description and of every C source, so
the same sources give the same token, and a changed source another one.
"""

from __future__ import annotations

import math
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import Any

from ..interface import (
    AUTHOR,
    DESCRIPTIONS,
    FEEDTHROUGH,
    MODEL_VERSION,
    UNITS,
    Variable,
    block_variables,
)
from ..variables import range_attributes, scalars, start_text, value_references
from ..version import __version__

TOKEN_PLACEHOLDER = "{00000000-0000-0000-0000-000000000000}"
"""Stands for the instantiation token until the files it is computed from are known."""

TOKEN_NAMESPACE = uuid.UUID("5b4f2c3e-7d0a-5e8e-9a55-6879647263a1")
"""UUID 5 namespace of the native FMUs' tokens (fixed: a token depends on the files only)."""

GENERATION_TOOL = f"hydrocosim {__version__} (native C, fmus/native)"

TIME_DESCRIPTION = "Simulation time"
"""FMI 3.0's independent variable ``time`` (as the pythonfmu3 shells declare it)."""

LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with fmi{v}Warning status."),
    ("logStatusDiscard", "Log messages with fmi{v}Discard status."),
    ("logStatusError", "Log messages with fmi{v}Error status."),
    ("logStatusFatal", "Log messages with fmi{v}Fatal status."),
    ("logAll", "Log all messages."),
)


def shell_core(block: str) -> type:
    """The shell core class the pythonfmu FMUs of ``block`` run: ``<block>Core`` of
    :mod:`hydrocosim.fmus.shells`, :mod:`~hydrocosim.fmus.elastic_shell` or
    :mod:`~hydrocosim.fmus.load_schedule_shell`."""
    from .. import elastic_shell, load_schedule_shell, shells

    for module in (shells, elastic_shell, load_schedule_shell):
        core = getattr(module, f"{block}Core", None)
        if core is not None:
            return core
    raise ValueError(f"no shell core {block}Core")


def output_start_values(block: str) -> dict[str, float]:
    """The outputs of ``block`` right after instantiation with the default parameters and
    inputs, read in value-reference order through the block's shell core
    (:mod:`hydrocosim.fmus.shells`), as pythonfmu writes them as FMI 2.0 start values."""
    core = shell_core(block)

    class Probe(core):  # type: ignore[misc, valid-type]  # a class chosen at run time
        def log_error(self, message: str) -> None:
            raise RuntimeError(f"{block} at its defaults: {message}")

        def log_warning(self, message: str) -> None:
            raise RuntimeError(f"{block} at its defaults: {message}")

        def log_discard(self, message: str) -> None:
            raise RuntimeError(f"{block} at its defaults: {message}")

    probe = Probe()
    variables = block_variables(block)
    for v in variables:
        if v.causality != "output":
            setattr(probe, v.name, v.start)
    probe.setup_core()
    return {v.name: float(getattr(probe, v.name)) for v in variables if v.causality == "output"}


def instantiation_token(contents: Mapping[str, bytes]) -> str:
    """``{uuid5}`` of the named files' contents (in name order), each with the placeholder
    token in place of the token."""
    digest = "\n".join(
        f"{name}:{uuid.uuid5(TOKEN_NAMESPACE, data.hex())}"
        for name, data in sorted(contents.items())
    )
    return "{" + str(uuid.uuid5(TOKEN_NAMESPACE, digest)) + "}"


def _float(value: float) -> str:
    """Shortest round-tripping decimal form (as pythonfmu writes start values)."""
    return repr(float(value))


def _units(variables: list[Variable], extra: tuple[str, ...] = ()) -> ET.Element:
    """The units of the Real variables and ``extra`` (FMI 3.0: ``s`` of ``time``)."""
    defs = ET.Element("UnitDefinitions")
    for name in sorted({str(v.unit) for v in variables if v.type == "Real"} | set(extra)):
        unit = ET.SubElement(defs, "Unit", {"name": name})
        spec = UNITS[name]
        attrib = {k: str(e) for k, e in spec.items() if k != "factor"}
        if "factor" in spec:
            attrib["factor"] = f"{spec['factor']:.17g}"
        ET.SubElement(unit, "BaseUnit", attrib)
    return defs


def _log_categories(fmi_version: int) -> ET.Element:
    node = ET.Element("LogCategories")
    for name, text in LOG_CATEGORIES:
        ET.SubElement(node, "Category", {"name": name, "description": text.format(v=fmi_version)})
    return node


def _type_definitions(variables: list[Variable], fmi_version: int) -> ET.Element | None:
    """``TypeDefinitions`` of the Enumerations the variables use (FMI 2.0 ``SimpleType``,
    FMI 3.0 ``EnumerationType``), or None."""
    used = {
        v.enumeration.name: v.enumeration
        for v in variables
        if v.type == "Enumeration" and v.enumeration is not None
    }
    if not used:
        return None
    defs = ET.Element("TypeDefinitions")
    for e in used.values():
        if fmi_version == 2:
            node = ET.SubElement(ET.SubElement(defs, "SimpleType", {"name": e.name}), "Enumeration")
        else:
            node = ET.SubElement(defs, "EnumerationType", {"name": e.name})
        for k, (item, text) in enumerate(zip(e.items, e.descriptions, strict=True), start=1):
            ET.SubElement(node, "Item", {"name": item, "value": str(k), "description": text})
    return defs


def model_description(
    block: str, fmi_version: int, token: str, source_files: list[str] | None = None
) -> str:
    """The modelDescription.xml of the native FMU of ``block`` (``source_files``: the C files
    an importer compiles, listed in FMI 2.0's ``SourceFiles``)."""
    variables = block_variables(block)
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": f"{fmi_version}.0",
            "modelName": block,
            ("guid" if fmi_version == 2 else "instantiationToken"): token,
            "description": DESCRIPTIONS[block],
            "author": AUTHOR,
            "version": MODEL_VERSION,
            "generationTool": GENERATION_TOOL,
            "variableNamingConvention": "structured",
        },
    )
    if fmi_version == 2:
        root.set("numberOfEventIndicators", "0")
        cs = ET.SubElement(
            root,
            "CoSimulation",
            {
                "modelIdentifier": block,
                "needsExecutionTool": "false",
                "canHandleVariableCommunicationStepSize": "true",
                "canInterpolateInputs": "false",
                "canBeInstantiatedOnlyOncePerProcess": "false",
                "canNotUseMemoryManagementFunctions": "true",
                "canGetAndSetFMUstate": "true",
                "canSerializeFMUstate": "true",
                "providesDirectionalDerivative": "false",
            },
        )
        if source_files:
            files = ET.SubElement(cs, "SourceFiles")
            for name in source_files:
                ET.SubElement(files, "File", {"name": name})
        root.append(_units(variables))
        types = _type_definitions(variables, 2)
        if types is not None:
            root.append(types)
        root.append(_log_categories(2))
        _fmi2_variables(root, block, variables)
    else:
        ET.SubElement(
            root,
            "CoSimulation",
            {
                "modelIdentifier": block,
                "needsExecutionTool": "false",
                "canBeInstantiatedOnlyOncePerProcess": "false",
                "canGetAndSetFMUState": "true",
                "canSerializeFMUState": "true",
                "canHandleVariableCommunicationStepSize": "true",
                "hasEventMode": "false",
            },
        )
        root.append(_units(variables, ("s",)))
        types = _type_definitions(variables, 3)
        if types is not None:
            root.append(types)
        root.append(_log_categories(3))
        _fmi3_variables(root, block, variables)
    ET.indent(root, space="\t")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"


def _fmi2_variables(root: ET.Element, block: str, variables: list[Variable]) -> None:
    starts = output_start_values(block)
    node = ET.SubElement(root, "ModelVariables")
    for name, vr, v, k in scalars(variables):
        attrib = {"name": name, "valueReference": str(vr), "description": v.description}
        attrib["causality"] = v.causality
        if v.causality == "parameter":
            attrib["variability"] = "fixed"
        if v.causality == "output":
            attrib["initial"] = "exact"
        sv = ET.SubElement(node, "ScalarVariable", attrib)
        start: Any = starts[v.name] if v.causality == "output" else v.start
        typed = {"start": start_text(v, start[k] if v.size else start)}
        if v.type == "Real":
            typed["unit"] = str(v.unit)
        if v.type == "Enumeration" and v.enumeration is not None:
            typed["declaredType"] = v.enumeration.name
        typed.update(range_attributes(v))
        ET.SubElement(sv, v.type, typed)
    index = {name: vr + 1 for name, vr, _, _ in scalars(variables)}  # 1-based, = vr + 1
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    for v in variables:
        if v.causality == "output":
            attrib = {"index": str(index[v.name])}
            deps = FEEDTHROUGH.get(block, {}).get(v.name)
            if deps is not None:
                attrib["dependencies"] = " ".join(str(index[d]) for d in deps)
            ET.SubElement(outputs, "Unknown", attrib)


FMI3_TYPES = {"Real": "Float64", "Integer": "Int32"}
"""FMI 3.0 element of each interface type (the others keep their names)."""


def _fmi3_variables(root: ET.Element, block: str, variables: list[Variable]) -> None:
    node = ET.SubElement(root, "ModelVariables")
    refs = value_references(variables)
    vrs = {v.name: vr for v, vr in zip(variables, refs, strict=True)}
    time_vr = refs[-1] + variables[-1].slots
    for v, vr in zip(variables, refs, strict=True):
        attrib = {"name": v.name, "valueReference": str(vr), "description": v.description}
        attrib["causality"] = v.causality
        attrib["variability"] = "fixed" if v.causality == "parameter" else "continuous"
        tag = FMI3_TYPES.get(v.type, v.type)
        if v.type == "String":
            ET.SubElement(ET.SubElement(node, tag, attrib), "Start", {"value": str(v.start)})
            continue
        if v.type == "Enumeration" and v.enumeration is not None:
            attrib["declaredType"] = v.enumeration.name
        if v.causality != "output":
            attrib["start"] = start_text(v, v.start)
        if v.type == "Real":
            attrib["unit"] = str(v.unit)
        attrib.update(range_attributes(v))
        element = ET.SubElement(node, tag, attrib)
        if v.size:
            ET.SubElement(element, "Dimension", {"start": str(v.size)})
    ET.SubElement(
        node,
        "Float64",
        {
            "name": "time",
            "valueReference": str(time_vr),
            "description": TIME_DESCRIPTION,
            "causality": "independent",
            "variability": "continuous",
            "unit": "s",
        },
    )
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.causality == "output"]
    knowns = initial_knowns(variables, time_vr)
    for kind in ("Output", "InitialUnknown"):
        for v in outputs:
            attrib = {"valueReference": str(vrs[v.name])}
            deps = FEEDTHROUGH.get(block, {}).get(v.name)
            if deps is not None:
                deps_vrs = [vrs[d] for d in deps] + (knowns if kind == "InitialUnknown" else [])
                attrib["dependencies"] = " ".join(str(vr) for vr in sorted(deps_vrs))
            ET.SubElement(structure, kind, attrib)


def initial_knowns(variables: list[Variable], time_vr: int) -> list[int]:
    """The value references an FMI 3.0 ``InitialUnknown`` depends on besides its direct
    inputs: every parameter (an output in initialisation mode is computed from the model
    built from them) and the independent ``time`` (the start time)."""
    refs = value_references(variables)
    return [vr for vr, v in zip(refs, variables, strict=True) if v.causality == "parameter"] + [
        time_vr
    ]


def _c_double(value: float) -> str:
    if math.isinf(value):
        return "HUGE_VAL" if value > 0 else "-HUGE_VAL"
    return repr(float(value))


def _c_string(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


C_TYPES = {
    "Real": "TYPE_REAL",
    "Integer": "TYPE_INTEGER",
    "Enumeration": "TYPE_ENUMERATION",
    "Boolean": "TYPE_BOOLEAN",
    "String": "TYPE_STRING",
}
"""``VariableType`` of ``fmu.h`` for each interface type."""


def config_header(block: str, fmi_version: int, token: str) -> str:
    """``config.h``: the model's name and token, ``VR_<name>`` of every variable (an array's:
    its first element's) and the variable table of ``fmu_instance.c``, one row per value
    reference of FMI 2.0's view (types, causality, start values, ranges, and the number of
    values the FMI 3.0 functions take at it: an array's size at its first element, 0 at the
    others)."""
    variables = block_variables(block)
    rows = []
    for name, _vr, v, k in scalars(variables):
        start = v.start[k] if v.size else v.start
        numeric = v.type in ("Real", "Integer", "Enumeration") and start is not None
        lo, hi = v.bounds
        values = 1 if fmi_version == 2 or not v.size else v.size if k == 0 else 0
        rows.append(
            "    {"
            + ", ".join(
                [
                    _c_string(name),
                    C_TYPES[v.type],
                    v.causality.upper(),
                    _c_double(float(start) if numeric else 0.0),
                    "1" if v.type == "Boolean" and start else "0",
                    _c_string(str(start)) if v.type == "String" else "NULL",
                    "1" if lo is not None else "0",
                    "1" if hi is not None else "0",
                    _c_double(lo if lo is not None else 0.0),
                    _c_double(hi if hi is not None else 0.0),
                    "1" if v.min_exclusive else "0",
                    "1" if v.max_exclusive else "0",
                    "1" if v.integer else "0",
                    str(values),
                ]
            )
            + "},"
        )
    refs = value_references(variables)
    names = [(v.name, vr) for v, vr in zip(variables, refs, strict=True)]
    n_slots = len(rows)
    if fmi_version == 3:
        rows.append(
            '    {"time", TYPE_REAL, INDEPENDENT, 0.0, 0, NULL, 0, 0, 0.0, 0.0, 0, 0, 0, 1},'
        )
        names.append(("time", n_slots))
    lines = [
        f"/* config.h of the native {block} FMU (FMI {fmi_version}.0): generated by",
        " * hydrocosim.fmus.native.generate from fmus/physics/parameters.toml and",
        " * fmus/interface.py. Do not edit: rebuild. */",
        "#ifndef HC_CONFIG_H",
        "#define HC_CONFIG_H",
        "",
        "#ifndef FMI_VERSION",
        f"#define FMI_VERSION {fmi_version}",
        "#endif",
        f'#define MODEL_NAME "{block}"',
        f"#define MODEL_IDENTIFIER {block}",
        f'#define INSTANTIATION_TOKEN "{token}"',
        f"#define N_VARIABLES {len(rows)}",
        "",
        *(f"#define VR_{name} {vr}" for name, vr in names),
        "",
        "#endif /* HC_CONFIG_H */",
        "",
        "#if defined(HC_DEFINE_VARIABLES) && !defined(HC_VARIABLES_DEFINED)",
        "#define HC_VARIABLES_DEFINED",
        "#include <math.h>",
        "/* name, type, causality, start, Boolean start, String start,",
        "   has min, has max, min, max, min excluded, max excluded, a whole number,",
        "   values at this VR */",
        "const VariableInfo VARIABLES[N_VARIABLES] = {",
        *rows,
        "};",
        "#endif",
        "",
    ]
    return "\n".join(lines)


LIMITS_HEADER = "hc_limits.h"
"""The generated header of the kernel's size limits (:func:`limits_header`)."""


def limits_header() -> str:
    """``hc_limits.h``: the kernel's size limits from ``[limits]`` of ``parameters.toml``
    (:func:`hydrocosim.fmus.physics.parameters.limits`), the ones the scenario reader and the
    pythonfmu FMUs check: a closure law's points, a load schedule's changes, the MOC reaches,
    the characters of a number (the token buffer holds one more) and the substeps of a step."""
    from ..physics.parameters import limits

    lim = limits()
    return "\n".join(
        [
            "/* hc_limits.h of the native FMUs: generated by hydrocosim.fmus.native.generate",
            " * from [limits] of fmus/physics/parameters.toml. Do not edit: rebuild. */",
            "#ifndef HC_LIMITS_H",
            "#define HC_LIMITS_H",
            f"#define HC_LAW_MAX_POINTS {lim.law_points}",
            f"#define HC_LOAD_MAX_CHANGES {lim.load_changes}",
            f"#define HC_MOC_MAX_REACHES {lim.moc_reaches}",
            f"#define HC_TOKEN_SIZE {lim.token_chars + 1} /* the characters of a number + 1 */",
            f"#define HC_MAX_SUBSTEPS {float(lim.substeps)!r}",
            "#endif",
            "",
        ]
    )


def build_description(block: str, source_files: list[str], fmi_version: int = 3) -> str:
    """FMI 3.0 ``sources/buildDescription.xml``: one C99 source file set for ``block``."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": block})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in source_files:
        ET.SubElement(files, "SourceFile", {"name": name})
    ET.SubElement(
        files, "PreprocessorDefinition", {"name": "FMI_VERSION", "value": str(fmi_version)}
    )
    ET.SubElement(config, "Library", {"name": "m"})
    ET.indent(root, space="\t")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"
