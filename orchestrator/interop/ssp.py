"""SSP 1.0 packages of the coupled system: export a scenario, read and run a package.

``hydrocosim export SCENARIO -o system.ssp`` writes a zip with ``SystemStructure.ssd`` (the three
components, their connections, the default experiment with the step as an OSP
``FixedStepAlgorithm`` annotation, the unit definitions and the hydrocosim scenario as an
annotation), one parameter-value file ``resources/<Component>.ssv`` per component (every
parameter the master would set, in a set named :data:`PARAMETER_SET`) and the FMUs under
``resources/``. The same file runs in libcosim (libcosimpy), ecos (ecospy), ``fmpy.ssp`` and
``hydrocosim run system.ssp``; docs/interop.md says what each tool does with it.

The writing and reading functions serve any system: an :class:`SspSystem` of other FMUs,
written with :func:`write_ssp`, runs through the generic master (:mod:`hydrocosim.interop.run`).

The load torque, a master-side manipulator in hydrocosim, becomes part of the package: a constant
load is the start value of the unconnected input ``Shafting.load_torque`` (set in the
parameter set); a schedule with changes becomes a ``LoadSchedule`` component connected to it:
the native LoadSchedule FMU (``fmus/native/c/load_schedule.c``) in a package of native blocks,
else the pythonfmu one (``fmus/slaves/hydrocosim_load_schedule.py``).

Element prefixes are exactly ``ssd:``, ``ssc:``, ``ssv:`` and ``osp:``: libcosim's parser matches
the prefixed names literally rather than the namespaces.
"""

from __future__ import annotations

import json
import math
import shutil
import stat
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from hydrocosim.fmus.interface import UNITS

from ..cosim.connections import Connection, VariableRef
from ..cosim.model import read_model_info
from ..cosim.ordering import transfer_order
from ..cosim.simulator import ParameterValue
from ..errors import ModelError, ScenarioError
from ..unit.interface import BLOCKS, SHAFTING, unit_connections
from ..unit.scenario import Scenario, ScenarioLike, resolve_scenario
from .ssp_system import LOAD_SCHEDULE as LOAD_SCHEDULE  # re-exported: the package's contents
from .ssp_system import SspComponent as SspComponent
from .ssp_system import SspSystem as SspSystem
from .ssp_system import component_connectors as component_connectors
from .ssp_system import load_schedule_fmu as load_schedule_fmu
from .ssp_system import load_schedule_parameters as load_schedule_parameters

SSD_FILE = "SystemStructure.ssd"
PARAMETER_SET = "hydrocosim"
"""Name of the parameter set of every component (ecos applies a set only when named)."""
ANNOTATION_TYPE = "org.hydrocosim"
"""Type of the SSD annotation that carries the hydrocosim scenario."""
COUPLING_ANNOTATION_TYPE = "org.hydrocosim.coupling"
"""Type of the SSD annotation that carries the coupling the package was made for (scheme,
order, extrapolation, master inputs): an annotation holds one element (SSP schema)."""

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "hc": "urn:hydrocosim:ssp",
}
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def system_from_scenario(
    scenario: Scenario, scenario_file: Path | None, fmu_paths: Mapping[str, Path]
) -> SspSystem:
    """The system of a validated scenario, with the FMUs of ``fmu_paths`` (block → file; a
    ``LoadSchedule`` entry is needed when the load has changes)."""
    from ..unit.runner import block_parameters

    models = {b: read_model_info(Path(fmu_paths[b])) for b in BLOCKS}
    params = block_parameters(scenario, models, scenario_file)
    connections = unit_connections()
    order = list(scenario.coupling.order or transfer_order(models, connections, BLOCKS))
    load = scenario.load
    if load.changes:
        if LOAD_SCHEDULE not in fmu_paths:
            raise ModelError("the load has changes: a LoadSchedule FMU is needed")
        models[LOAD_SCHEDULE] = read_model_info(Path(fmu_paths[LOAD_SCHEDULE]))
        params[LOAD_SCHEDULE] = load_schedule_parameters(load)
        connections.append(
            Connection.parse(f"{LOAD_SCHEDULE}.load_torque", f"{SHAFTING}.load_torque")
        )
    else:
        params[SHAFTING]["load_torque"] = float(load.initial)
    connected = {(c.target.block, c.target.variable) for c in connections}
    components = {}
    # the load source first, then the blocks (a source: any transfer order serves it)
    names = sorted(models, key=lambda n: n != LOAD_SCHEDULE)
    for name in names:
        connectors = component_connectors(name, models[name], connected)
        components[name] = SspComponent(name, f"resources/{name}.fmu", params[name], connectors)
    return SspSystem(
        package_name(scenario.scenario.case),
        components,
        connections,
        0.0,
        scenario.scenario.end_time,
        scenario.coupling.fixed_step,
        scenario.model_dump(mode="json"),
        coupling={
            "scheme": scenario.coupling.scheme,
            "order": order,
            "extrapolation": scenario.coupling.extrapolation,
        },
        master_inputs=[(LOAD_SCHEDULE, f"{SHAFTING}.load_torque")] if load.changes else [],
        system_name="HydropowerUnit",
        description="Penstock+turbine, governor+servo and shafting of a hydropower unit "
        "(hydrocosim, docs/model.md)",
    )


def package_name(case: str) -> str:
    """The package's (``SystemStructureDescription``) name: ``hydrocosim_`` and the case made
    an identifier (``1.1`` -> ``hydrocosim_1_1``, ``load+7.5`` -> ``hydrocosim_load_plus7_5``):
    SSP allows any name, but tools such as OMSimulator refuse a package whose name is not an
    identifier."""
    text = case.replace("+", "_plus").replace("-", "_")
    name = "".join(c if c.isascii() and c.isalnum() else "_" for c in text)
    return "hydrocosim_" + "_".join(part for part in name.split("_") if part)


# -- writing ---------------------------------------------------------------------------------
def _parameter_set_xml(parameters: Mapping[str, ParameterValue]) -> ET.Element:
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
    holder = ET.SubElement(root, _q("ssv", "Parameters"))
    scalars: list[tuple[str, Any]] = []
    for name, value in parameters.items():  # SSP 1.0 has no arrays: an array's elements
        if isinstance(value, tuple):
            scalars += [(f"{name}[{i}]", x) for i, x in enumerate(value, start=1)]
        else:
            scalars.append((name, value))
    for name, value in scalars:
        p = ET.SubElement(holder, _q("ssv", "Parameter"), {"name": name})
        if isinstance(value, bool):
            ET.SubElement(p, _q("ssv", "Boolean"), {"value": "true" if value else "false"})
        elif isinstance(value, str):
            ET.SubElement(p, _q("ssv", "String"), {"value": value})
        elif isinstance(value, int):
            ET.SubElement(p, _q("ssv", "Integer"), {"value": str(value)})
        else:
            ET.SubElement(p, _q("ssv", "Real"), {"value": repr(float(value))})
    return root


def _units_xml(used: set[str], extra: Mapping[str, Mapping[str, Any]]) -> ET.Element:
    units = ET.Element(_q("ssd", "Units"))
    for name in sorted(used):
        known = extra.get(name, UNITS.get(name))
        if known is None:
            raise ModelError(
                f"connector unit {name!r} has no definition; expected one of "
                f"{', '.join(UNITS)} or an entry in SspSystem.units"
            )
        spec = dict(known)
        unit = ET.SubElement(units, _q("ssc", "Unit"), {"name": name})
        attrib = {k: str(v) for k, v in spec.items() if k != "factor"}
        if "factor" in spec:
            attrib["factor"] = repr(float(spec["factor"]))
        ET.SubElement(unit, _q("ssc", "BaseUnit"), attrib)
    return units


def ssd_xml(system: SspSystem) -> ET.Element:
    """The ``SystemStructure.ssd`` document of ``system`` (parameters in ``.ssv`` files)."""
    root = ET.Element(
        _q("ssd", "SystemStructureDescription"), {"name": system.name, "version": "1.0"}
    )
    attrib = {"name": system.system_name}
    if system.description:
        attrib["description"] = system.description
    sys_el = ET.SubElement(root, _q("ssd", "System"), attrib)
    elements = ET.SubElement(sys_el, _q("ssd", "Elements"))
    used_units: set[str] = set()
    for comp in system.components.values():
        c = ET.SubElement(
            elements,
            _q("ssd", "Component"),
            {"name": comp.name, "source": comp.source, "type": "application/x-fmu-sharedlibrary"},
        )
        connectors = ET.SubElement(c, _q("ssd", "Connectors"))
        for name, kind, unit in comp.connectors:
            k = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": name, "kind": kind})
            ET.SubElement(k, _q("ssc", "Real"), {"unit": unit} if unit else {})
            if unit:
                used_units.add(unit)
        if comp.parameters:
            bindings = ET.SubElement(c, _q("ssd", "ParameterBindings"))
            ET.SubElement(
                bindings,
                _q("ssd", "ParameterBinding"),
                {"source": f"resources/{comp.name}.ssv", "type": "application/x-ssp-parameter-set"},
            )
    conns = ET.SubElement(sys_el, _q("ssd", "Connections"))
    for conn in system.connections:
        ET.SubElement(
            conns,
            _q("ssd", "Connection"),
            {
                "startElement": conn.source.block,
                "startConnector": conn.source.variable,
                "endElement": conn.target.block,
                "endConnector": conn.target.variable,
            },
        )
    root.append(_units_xml(used_units, system.units))
    experiment = {"startTime": repr(system.start)}
    if system.stop is not None:
        experiment["stopTime"] = repr(system.stop)
    exp = ET.SubElement(root, _q("ssd", "DefaultExperiment"), experiment)
    if system.step is not None:
        ann = ET.SubElement(
            ET.SubElement(exp, _q("ssd", "Annotations")),
            _q("ssc", "Annotation"),
            {"type": "com.opensimulationplatform"},
        )
        ET.SubElement(
            ET.SubElement(ann, _q("osp", "Algorithm")),
            _q("osp", "FixedStepAlgorithm"),
            {"baseStepSize": repr(system.step)},
        )
    if system.scenario is not None:
        ann = ET.SubElement(
            ET.SubElement(root, _q("ssd", "Annotations")),
            _q("ssc", "Annotation"),
            {"type": ANNOTATION_TYPE},
        )
        ET.SubElement(
            ann, _q("hc", "Scenario"), {"json": json.dumps(system.scenario, sort_keys=True)}
        )
    if system.coupling is not None:
        holder = root.find(_q("ssd", "Annotations"))
        if holder is None:
            holder = ET.SubElement(root, _q("ssd", "Annotations"))
        ann = ET.SubElement(holder, _q("ssc", "Annotation"), {"type": COUPLING_ANNOTATION_TYPE})
        coupling = ET.SubElement(
            ann,
            _q("hc", "Coupling"),
            {
                "scheme": str(system.coupling["scheme"]),
                "order": " ".join(system.coupling["order"]),
                "extrapolation": str(system.coupling["extrapolation"]),
            },
        )
        for component, target in system.master_inputs:
            ET.SubElement(
                coupling, _q("hc", "MasterInput"), {"component": component, "target": target}
            )
    return root


def _xml_bytes(element: ET.Element) -> bytes:
    ET.indent(element)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(element, "utf-8") + b"\n"


ZIP_DATE = (1980, 1, 1, 0, 0, 0)
"""Timestamp of every member of a written package (the earliest a zip can hold): the same
system gives the same bytes."""


def _zip_info(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.create_system = 3
    info.external_attr = 0o644 << 16
    return info


def write_ssp(system: SspSystem, fmu_files: Mapping[str, Path], out: Path | str) -> Path:
    """Write the package: SSD, one ``.ssv`` per component and the FMUs (``fmu_files`` by
    component name); written to a temporary name, then renamed. Members have a fixed
    timestamp and mode, in a fixed order: the same system and FMUs give the same bytes."""
    from ..results import atomic_write

    def write(p: Path) -> None:
        written: set[str] = set()  # components may share an FMU (the units of a plant)
        with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(_zip_info(SSD_FILE), _xml_bytes(ssd_xml(system)))
            for comp in system.components.values():
                if comp.parameters:
                    z.writestr(
                        _zip_info(f"resources/{comp.name}.ssv"),
                        _xml_bytes(_parameter_set_xml(comp.parameters)),
                    )
                if comp.source in written:
                    continue
                written.add(comp.source)
                with (
                    Path(fmu_files[comp.name]).open("rb") as src,
                    z.open(_zip_info(comp.source), "w") as dst,
                ):
                    shutil.copyfileobj(src, dst)

    return atomic_write(Path(out), write)


def export_ssp(
    scenario: ScenarioLike,
    out: Path | str,
    overrides: Mapping[str, Any] | None = None,
    fmu_paths: Mapping[str, Path] | None = None,
) -> Path:
    """``hydrocosim export``: the scenario's coupled system as an SSP 1.0 package at ``out``.

    The FMUs are those of the scenario's ``[fmus]`` section, else ``fmu_paths``, else the built
    ones; the LoadSchedule FMU (``fmu_paths["LoadSchedule"]``, else :func:`load_schedule_fmu`)
    is built on demand. Raises the scenario's bad-input errors, and an
    :class:`~hydrocosim.results.OutputError` (before anything is built) if ``out`` cannot be
    written or is the scenario or one of its FMUs (the message names it ``output``).
    """
    from ..results import check_output_file
    from ..unit.fmu_sets import resolve_fmu_paths

    scenario, scenario_file = resolve_scenario(scenario, overrides)
    if scenario.coupling.is_adaptive:  # before anything is built
        raise ScenarioError(
            "<scenario>" if scenario_file is None else str(scenario_file),
            "coupling.step",
            "an SSP package fixes its communication step (the OSP FixedStepAlgorithm); "
            'expected a step in seconds, got "adaptive"',
        )
    given = [Path(p) for p in (fmu_paths or {}).values()]
    base = scenario_file.parent if scenario_file is not None else Path.cwd()
    given += [base / f for f in scenario.fmus.files().values()]
    inputs = ([scenario_file] if scenario_file is not None else []) + given
    check_output_file(Path(out), "output", inputs=inputs)
    from ..unit.plant_scenario import PlantScenario

    if isinstance(scenario, PlantScenario):  # the units and the Waterway (docs/plant.md)
        from .plant_ssp import system_from_plant

        plant, files = system_from_plant(scenario, scenario_file, fmu_paths)
        return write_ssp(plant, files, out)
    paths: dict[str, Path] = dict(resolve_fmu_paths(scenario, scenario_file, fmu_paths))
    if scenario.load.changes:
        schedule = (fmu_paths or {}).get(LOAD_SCHEDULE)
        paths[LOAD_SCHEDULE] = Path(schedule) if schedule else load_schedule_fmu(scenario)
    system = system_from_scenario(scenario, scenario_file, paths)
    return write_ssp(system, paths, out)


# -- reading ---------------------------------------------------------------------------------
MAX_XML_BYTES = 16 << 20
"""Largest ``SystemStructure.ssd`` or ``.ssv`` member read into memory (16 MiB)."""
MAX_FMU_BYTES = 2 << 30
"""Largest FMU member unpacked (2 GiB, to disk)."""
MAX_RATIO = 200
"""Largest compression ratio of a member over 1 MiB: a larger one is a decompression bomb
(FMUs are zip files already and hardly compress)."""


def _bad(path: Path, field: str, expected: str) -> ScenarioError:
    """A malformed package: one line naming the package, the member and field, and what was
    expected (exit status 2)."""
    return ScenarioError(str(path), field, expected)


def _member(z: zipfile.ZipFile, path: Path, name: str, limit: int, field: str) -> zipfile.ZipInfo:
    """The member ``name``, its sizes checked before anything is read."""
    try:
        info = z.getinfo(name)
    except KeyError:
        raise _bad(path, field, f"expected {name} in the package, it is not there") from None
    if info.file_size > limit:
        raise _bad(
            path, field, f"{name} is {info.file_size} bytes unpacked; expected at most {limit}"
        )
    if info.file_size > (1 << 20) and info.file_size > MAX_RATIO * max(info.compress_size, 1):
        raise _bad(
            path,
            field,
            f"{name} unpacks {info.file_size} bytes from {info.compress_size} (a decompression "
            f"bomb); expected a ratio of at most {MAX_RATIO}",
        )
    return info


def _read_member(z: zipfile.ZipFile, path: Path, name: str, field: str) -> bytes:
    info = _member(z, path, name, MAX_XML_BYTES, field)
    try:
        with z.open(info) as fh:
            data = fh.read(MAX_XML_BYTES + 1)
    except (zipfile.BadZipFile, OSError, RuntimeError, NotImplementedError) as exc:
        raise _bad(path, field, f"cannot read {name}: {exc}") from None
    if len(data) > MAX_XML_BYTES:
        raise _bad(path, field, f"{name} is larger than {MAX_XML_BYTES} bytes unpacked")
    return data


def _xml(data: bytes, path: Path, field: str) -> ET.Element:
    try:
        return ET.fromstring(data)
    except ET.ParseError as exc:
        raise _bad(path, field, f"expected well-formed XML: {exc}") from None


def _number(text: str | None, path: Path, field: str, what: str = "a number") -> float:
    try:
        value = float(text) if text is not None else math.nan
    except ValueError:
        raise _bad(path, field, f"expected {what}, got {text!r}") from None
    if not math.isfinite(value):
        raise _bad(path, field, f"{text} is not a number this field takes; expected {what}")
    return value


def _value(p: ET.Element, path: Path, field: str) -> ParameterValue:
    for kind in ("Real", "Integer", "Boolean", "String"):
        node = p.find(f"ssv:{kind}", NS)
        if node is None:
            continue
        text = node.get("value")
        if text is None:
            raise _bad(path, field, f"expected a value attribute on its {kind}")
        if kind == "Real":
            return _number(text, path, field, "a finite Real")
        if kind == "Integer":
            try:
                return int(text)
            except ValueError:
                raise _bad(path, field, f"expected an Integer, got {text!r}") from None
        if kind == "Boolean":
            low = text.strip().lower()
            if low not in ("true", "false", "1", "0"):
                raise _bad(path, field, f"expected true or false, got {text!r}")
            return low in ("true", "1")
        return text
    raise _bad(path, field, "expected a Real, Integer, Boolean or String value")


def _parameter_set(node: ET.Element, path: Path, member: str) -> dict[str, ParameterValue]:
    out: dict[str, ParameterValue] = {}
    for p in node.findall("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name") or ""
        field = f"{member}: parameter {name or '(no name)'}"
        if not name:
            raise _bad(path, field, "expected a name attribute")
        if name in out:
            raise _bad(path, field, "expected each parameter once, it is set twice")
        out[name] = _value(p, path, field)
    return out


def _regular_file(path: Path, what: str) -> None:
    """Refuse what is not a regular file (a FIFO would block, a folder is no package)."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise _bad(path, "(file)", "file does not exist") from None
    except OSError as exc:
        raise _bad(path, "(file)", f"cannot read: {exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise _bad(path, "(file)", f"expected {what} (a regular file)")


def read_ssp(path: Path | str) -> SspSystem:
    """The system described by an SSP package.

    Only the members the SSD references are read, each after its size is checked; the
    experiment's step count is bounded (the scenario's :data:`MAX_STEPS`) before anything is
    allocated. Anything malformed is a :class:`ScenarioError` (exit 2) naming the package, the
    member and field, and what was expected.
    """
    path = Path(path)
    _regular_file(path, "an SSP package")
    try:
        z = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as exc:
        raise _bad(path, "(file)", f"expected an SSP package (a zip archive): {exc}") from None
    with z:
        root = _xml(_read_member(z, path, SSD_FILE, SSD_FILE), path, SSD_FILE)
        members = set(z.namelist())
        system_el = root.find("ssd:System", NS)
        if system_el is None:
            raise _bad(path, f"{SSD_FILE}: System", "expected an ssd:System element")
        components: dict[str, SspComponent] = {}
        for c in system_el.findall("ssd:Elements/ssd:Component", NS):
            name = c.get("name") or ""
            field = f"{SSD_FILE}: Component {name or '(no name)'}"
            if not name or name in components:
                raise _bad(path, field, "expected a name of its own (missing or used twice)")
            source = c.get("source") or ""
            if source not in members:
                raise _bad(
                    path, f"{field} source", f"expected an FMU in the package, got {source!r}"
                )
            _member(z, path, source, MAX_FMU_BYTES, f"{field} source")
            comp = SspComponent(name, source)
            for k in c.findall("ssd:Connectors/ssd:Connector", NS):
                real = k.find("ssc:Real", NS)
                comp.connectors.append(
                    (
                        k.get("name", ""),
                        k.get("kind", ""),
                        real.get("unit") if real is not None else None,
                    )
                )
            for b in c.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                ref = b.get("source")
                sets = []
                if ref:
                    data = _read_member(z, path, ref, f"{field} ParameterBinding source")
                    sets.append((ref, _parameter_set(_xml(data, path, ref), path, ref)))
                for ps in b.findall("ssd:ParameterValues/ssv:ParameterSet", NS):
                    where = f"{field} ParameterValues"
                    sets.append((where, _parameter_set(ps, path, where)))
                for where, values in sets:
                    comp.parameters.update(values)
                    comp.origins.update(dict.fromkeys(values, where))
            components[name] = comp
    connections = []
    for c in system_el.findall("ssd:Connections/ssd:Connection", NS):
        ends = [c.get(a) or "" for a in ("startElement", "startConnector", "endElement")]
        ends.append(c.get("endConnector") or "")
        field = f"{SSD_FILE}: Connection {ends[0]}.{ends[1]} -> {ends[2]}.{ends[3]}"
        for element in (ends[0], ends[2]):
            if element not in components:
                raise _bad(path, field, f"expected a component of the system, got {element!r}")
        if not ends[1] or not ends[3]:
            raise _bad(path, field, "expected a startConnector and an endConnector")
        # by attribute: a component's name may hold dots (a plant's unit1.Shafting)
        connections.append(Connection(VariableRef(ends[0], ends[1]), VariableRef(ends[2], ends[3])))
    system = SspSystem(root.get("name", path.stem), components, connections)
    system.system_name = system_el.get("name", system.system_name)
    system.description = system_el.get("description", "")
    exp = root.find("ssd:DefaultExperiment", NS)
    field = f"{SSD_FILE}: DefaultExperiment"
    if exp is not None:
        system.start = _number(exp.get("startTime", "0"), path, f"{field} startTime")
        if exp.get("stopTime") is not None:
            system.stop = _number(exp.get("stopTime"), path, f"{field} stopTime")
        fixed = exp.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
        if fixed is not None:
            system.step = _number(
                fixed.get("baseStepSize"), path, f"{field} FixedStepAlgorithm baseStepSize"
            )
    for ann in root.findall("ssd:Annotations/ssc:Annotation", NS):
        if ann.get("type") not in (ANNOTATION_TYPE, COUPLING_ANNOTATION_TYPE):
            continue
        where = f"{SSD_FILE}: Annotation {ann.get('type')}"
        node = ann.find("hc:Scenario", NS)
        if node is not None:
            try:
                system.scenario = json.loads(node.get("json", "null"))
            except ValueError as exc:
                raise _bad(path, f"{where} Scenario", f"expected JSON: {exc}") from None
            if not isinstance(system.scenario, dict):
                raise _bad(path, f"{where} Scenario", "expected a JSON object")
        coupling = ann.find("hc:Coupling", NS)
        if coupling is not None:
            system.coupling = {
                "scheme": coupling.get("scheme", "jacobi"),
                "order": (coupling.get("order") or "").split(),
                "extrapolation": coupling.get("extrapolation", "none"),
            }
            for m in coupling.findall("hc:MasterInput", NS):
                system.master_inputs.append((m.get("component") or "", m.get("target") or ""))
    check_experiment(system, path)
    return system


def check_experiment(system: SspSystem, path: Path, stop: float | None = None) -> int:
    """The number of communication steps of the package's experiment (with ``stop`` instead
    of its stop time), checked before anything is allocated: a stop time after the start, a
    step > 0 that divides the span, at most the scenario's :data:`MAX_STEPS` steps."""
    from ..unit.scenario import MAX_STEPS

    field = f"{SSD_FILE}: DefaultExperiment"
    end = stop if stop is not None else system.stop
    if end is None:
        return 0  # checked when the package is run
    if system.step is None:
        return 0
    if not system.step > 0.0:
        raise _bad(
            path, f"{field} FixedStepAlgorithm baseStepSize", f"expected > 0, got {system.step}"
        )
    if not end > system.start:
        raise _bad(path, f"{field} stopTime", f"expected > startTime {system.start}, got {end}")
    ratio = (end - system.start) / system.step
    if not ratio <= MAX_STEPS:
        raise _bad(
            path,
            f"{field} stopTime",
            f"expected at most {MAX_STEPS} steps of {system.step} s, got {ratio:.3g}",
        )
    n = round(ratio)
    if n < 1 or not math.isclose(system.start + n * system.step, end, rel_tol=1e-9):
        raise _bad(
            path,
            f"{field} stopTime",
            f"the span [{system.start}, {end}] s is not a whole number of steps of {system.step} s",
        )
    return n


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name).strip(".") or "c"


def extract_fmus(path: Path | str, folder: Path | str) -> dict[str, Path]:
    """Unpack the package's FMUs into ``folder``, each component into a folder of its own
    (two components whose FMUs have the same file name keep both); returns their paths by
    component name."""
    path = Path(path)
    system = read_ssp(path)
    folder = Path(folder)
    out = {}
    with zipfile.ZipFile(path) as z:
        for i, comp in enumerate(system.components.values()):
            field = f"{SSD_FILE}: Component {comp.name} source"
            info = _member(z, path, comp.source, MAX_FMU_BYTES, field)
            target = folder / f"{i:03d}-{_safe(comp.name)}" / _safe(Path(comp.source).name)
            target.parent.mkdir(parents=True)
            try:
                with z.open(info) as src, target.open("wb") as dst:
                    shutil.copyfileobj(src, dst)
            except (zipfile.BadZipFile, OSError) as exc:
                raise _bad(path, field, f"cannot unpack {comp.source}: {exc}") from None
            out[comp.name] = target
    return out


def ssp_temp_dir() -> tempfile.TemporaryDirectory:
    """A temporary folder for unpacked FMUs (removed on cleanup)."""
    return tempfile.TemporaryDirectory(prefix="hydrocosim_ssp_")
