"""FMI 3.0 versions of the FMUs (pythonfmu3, fmus/slaves3): the same interface as the
FMI 2.0 ones, and a mixed FMI 2.0 / 3.0 system gives exactly the all-2.0 numbers."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from interop_support import short_scenario

from hydrocosim.unit.runner import run_scenario

BLOCKS = ("PenstockTurbine", "GovernorServo", "Shafting", "ElasticPenstockTurbine")


@pytest.fixture(scope="module")
def fmi3_fmus(built_fmus3):
    return built_fmus3


@pytest.mark.parametrize("block", BLOCKS)
def test_fmi3_fmu_declares_the_fmi2_interface(fmi3_fmus, built_fmus, block):
    md3 = read_model_description(str(fmi3_fmus[block]))
    md2 = read_model_description(str(built_fmus[block]))
    assert md3.fmiVersion == "3.0" and md3.modelName == block
    assert md3.coSimulation.canHandleVariableCommunicationStepSize
    v3 = {v.name: v for v in md3.modelVariables if v.causality != "independent"}
    # FMI 2.0 has no arrays: an FMI 3.0 array is its indexed scalars name[1] ... name[n]
    v2 = {v.name: v for v in md2.modelVariables if "[" not in v.name}
    elements = {v.name: v for v in md2.modelVariables if "[" in v.name}
    assert list(v3) == list(dict.fromkeys(v.name.split("[")[0] for v in md2.modelVariables))
    for name, w in v3.items():
        if w.shape:
            v = elements[f"{name}[1]"]
            starts = [elements[f"{name}[{i}]"].start for i in range(1, w.shape[0] + 1)]
            assert [float(x) for x in w.start.split()] == [float(x) for x in starts], name
        else:
            v = v2[name]
            if v.causality in ("parameter", "input"):
                assert w.start == v.start or float(w.start) == float(v.start), name
        assert (w.causality, w.unit, w.description) == (v.causality, v.unit, v.description)
        assert w.valueReference == v.valueReference  # an array's: its first element's
        assert (w.min, w.max) == (v.min, v.max), name
    assert {u.name for u in md3.unitDefinitions} == {u.name for u in md2.unitDefinitions}


@pytest.mark.parametrize("kind", ["load", "closure"])
def test_mixed_fmi2_fmi3_system_matches_the_all_fmi2_run(fmi3_fmus, built_fmus, tmp_path, kind):
    scenario = short_scenario(tmp_path, kind)
    reference = run_scenario(scenario, fmu_paths=built_fmus, write=False).result.frame
    mixes = [
        {
            **built_fmus,
            "Shafting": fmi3_fmus["Shafting"],
            "GovernorServo": fmi3_fmus["GovernorServo"],
        },
        {**built_fmus, "PenstockTurbine": fmi3_fmus["PenstockTurbine"]},
        dict(fmi3_fmus),
    ]
    for paths in mixes:
        frame = run_scenario(scenario, fmu_paths=paths, write=False).result.frame
        assert list(frame.columns) == list(reference.columns)
        assert np.array_equal(frame.to_numpy(), reference.to_numpy())
