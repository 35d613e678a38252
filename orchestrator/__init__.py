"""hydrocosim: transient co-simulation of a hydropower unit.

The Python API is what the command line does, as functions (:mod:`hydrocosim.api`):
:func:`run`, :func:`suite`, :func:`steps`, :func:`export`, :func:`build` and :func:`turbine_fit`
(the surface-cluster turbine of a runner's characteristic); scenarios come from
files or are built in code (:class:`Scenario`); :func:`rotor_analysis` is the shaft's Campbell
diagram, critical speeds and stability (``hydrocosim rotor``). Subpackages:

* :mod:`hydrocosim.fmus` — the physics of the paper as plain functions and the FMUs over it;
* :mod:`hydrocosim.cosim` — the generic co-simulation master (knows nothing of hydropower);
* :mod:`hydrocosim.unit` — the hydropower unit's layer: interface, scenarios, runs, metrics;
* :mod:`hydrocosim.interop` — SSP packages and other co-simulation tools;
* :mod:`hydrocosim.studies` — design studies on ``dask.distributed``: :class:`Sweep`,
  :class:`Optimize`, :class:`Calibrate` (``pip install "hydrocosim[studies]"``).

Every name below but the exceptions and ``__version__`` is imported on first use.
"""

from typing import TYPE_CHECKING

from .errors import (
    FMUError,
    HydrocosimError,
    InvalidConnectionError,
    ModelError,
    RunError,
    RunInterrupted,
    ScenarioError,
)
from .fmus.version import __version__

if TYPE_CHECKING:
    from .api import StepStudy, SuiteResult, build, export, run, steps, suite, turbine_fit
    from .studies import Calibrate, Optimize, Sweep
    from .unit.rotor import RotorAnalysis, rotor_analysis
    from .unit.runner import RunOutput
    from .unit.scenario import Scenario, load_scenario

_LAZY = {
    **dict.fromkeys(
        ("StepStudy", "SuiteResult", "build", "export", "run", "steps", "suite", "turbine_fit"),
        "api",
    ),
    **dict.fromkeys(("Calibrate", "Optimize", "Sweep"), "studies"),
    **dict.fromkeys(("RotorAnalysis", "rotor_analysis"), "unit.rotor"),
    "RunOutput": "unit.runner",
    **dict.fromkeys(("Scenario", "load_scenario"), "unit.scenario"),
}
"""Names imported on first use, by the module that defines them: ``import hydrocosim`` (and
``hydrocosim --help``) loads neither numpy, scipy, pandas nor fmpy; the study classes also need
Dask and pymoo."""


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'hydrocosim' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "Calibrate",
    "FMUError",
    "HydrocosimError",
    "InvalidConnectionError",
    "ModelError",
    "Optimize",
    "RotorAnalysis",
    "RunError",
    "RunInterrupted",
    "RunOutput",
    "Scenario",
    "ScenarioError",
    "StepStudy",
    "SuiteResult",
    "Sweep",
    "__version__",
    "build",
    "export",
    "load_scenario",
    "rotor_analysis",
    "run",
    "steps",
    "suite",
    "turbine_fit",
]
