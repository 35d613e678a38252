"""SSP 1.0 packages of a plant (docs/plant.md, docs/interop.md): every unit's three blocks under
its name (``unit1_PenstockTurbine``, ...: component names are identifiers, as tools such as
OMSimulator want them), a ``<unit>_LoadSchedule`` for each unit whose load changes, and the
``Waterway``, with the plant's connections, parameters and transfer order, as the plant's run
has them (:func:`~hydrocosim.unit.plant.build_plant_execution`). Each FMU file goes into the
package once, whatever the number of units that run it. ``hydrocosim run`` of the package names
its results as the plant's run does (``unit1.Shafting.speed``: :func:`block_column`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from ..cosim.connections import Connection, VariableRef
from ..cosim.simulators import ParameterValue
from ..errors import ModelError
from ..unit.interface import BLOCKS, LOAD_TORQUE_INPUT
from ..unit.plant_scenario import PlantScenario
from .ssp_system import (
    LOAD_SCHEDULE,
    SspComponent,
    SspSystem,
    component_connectors,
    load_schedule_fmu,
    load_schedule_parameters,
)


def _sources(files: Mapping[str, Path]) -> dict[str, str]:
    """A package member per component: ``resources/<FMU file name>``, one per distinct file
    (a second file of the same name gets ``-2``, ...)."""
    by_file: dict[Path, str] = {}
    taken: set[str] = set()
    out = {}
    for name, path in files.items():
        key = Path(path).resolve()
        if key not in by_file:
            stem, k = Path(path).stem, 1
            member = f"resources/{stem}.fmu"
            while member in taken:
                k += 1
                member = f"resources/{stem}-{k}.fmu"
            taken.add(member)
            by_file[key] = member
        out[name] = by_file[key]
    return out


def component_name(block: str) -> str:
    """The package's name of a plant's block: ``unit1.Shafting`` -> ``unit1_Shafting``."""
    return block.replace(".", "_")


def block_column(scenario: PlantScenario) -> Callable[[str], str]:
    """The column of a run of the package as the plant's run names it: ``unit1_Shafting.x``
    -> ``unit1.Shafting.x`` (every unit's blocks and load source; other columns as they are)."""
    blocks = [f"{u}.{b}" for u in scenario.unit_names for b in (*BLOCKS, LOAD_SCHEDULE)]
    names = {component_name(b) + ".": b + "." for b in blocks}

    def rename(column: str) -> str:
        for ssp, block in names.items():
            if column.startswith(ssp):
                return block + column[len(ssp) :]
        return column

    return rename


def system_from_plant(
    scenario: PlantScenario,
    scenario_file: Path | None,
    fmu_paths: Mapping[str, Path] | None = None,
) -> tuple[SspSystem, dict[str, Path]]:
    """The plant's system and the FMU file of each component."""
    from ..unit.plant import build_plant_execution

    execution = build_plant_execution(scenario, scenario_file, fmu_paths)
    files: dict[str, Path] = {
        n: Path(getattr(s, "path", n)) for n, s in execution.simulators.items()
    }
    models = {n: s.model for n, s in execution.simulators.items()}
    params: dict[str, dict[str, ParameterValue]] = {
        n: dict(execution.parameters.get(n, {})) for n in execution.simulators
    }
    connections = list(execution.connections)
    master_inputs: list[tuple[str, str]] = []
    sources: list[str] = []
    for name, unit in zip(scenario.unit_names, scenario.unit_scenarios(), strict=True):
        shafting = f"{name}.{LOAD_TORQUE_INPUT[0]}"
        if not unit.load.changes:  # the input's start value, as the plant's run sets it
            continue
        source = f"{name}.{LOAD_SCHEDULE}"
        given = (fmu_paths or {}).get(LOAD_SCHEDULE)
        files[source] = Path(given) if given else load_schedule_fmu(unit)
        from ..cosim.model import read_model_info

        models[source] = read_model_info(files[source])
        params[source] = load_schedule_parameters(unit.load)
        target = VariableRef(shafting, LOAD_TORQUE_INPUT[1])
        connections.append(Connection(VariableRef(source, "load_torque"), target))
        master_inputs.append((source, str(target)))
        sources.append(source)
    connected = {(c.target.block, c.target.variable) for c in connections}
    member = _sources(files)
    components = {}
    for name in [*sources, *execution.simulators]:  # load sources first: any order serves them
        connectors = component_connectors(name, models[name], connected)
        new = component_name(name)
        components[new] = SspComponent(new, member[name], params.get(name, {}), connectors)

    def ref(r: VariableRef) -> VariableRef:
        return VariableRef(component_name(r.block), r.variable)

    connections = [Connection(ref(c.source), ref(c.target)) for c in connections]
    master_inputs = [
        (component_name(c), str(ref(VariableRef.parse_among(t, execution.simulators))))
        for c, t in master_inputs
    ]
    files = {component_name(n): p for n, p in files.items()}
    if not components:
        raise ModelError("a plant without blocks")
    system = SspSystem(
        f"hydrocosim-{scenario.scenario.case}",
        components,
        connections,
        0.0,
        scenario.scenario.end_time,
        scenario.coupling.fixed_step,  # export_ssp refuses adaptive steps before
        scenario.model_dump(mode="json"),
        coupling={
            "scheme": scenario.coupling.scheme,
            "order": [component_name(n) for n in execution.algorithm.order],
            "extrapolation": scenario.coupling.extrapolation,
        },
        master_inputs=master_inputs,
        system_name="HydropowerPlant",
        description=f"{scenario.outlets} hydropower units"
        + (" on one waterway" if scenario.waterway is not None else "")
        + " (hydrocosim, docs/plant.md)",
    )
    return system, files
