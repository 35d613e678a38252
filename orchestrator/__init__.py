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
  :class:`Optimize`, :class:`Calibrate` (imported on first use: ``pip install
  "hydrocosim[studies]"``).
"""

from .api import StepStudy, SuiteResult, build, export, run, steps, suite, turbine_fit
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
from .unit.rotor import RotorAnalysis, rotor_analysis
from .unit.runner import RunOutput
from .unit.scenario import Scenario, load_scenario

_STUDIES = ("Calibrate", "Optimize", "Sweep")
"""Study classes of :mod:`hydrocosim.studies`, imported on first use (Dask, pymoo)."""


def __getattr__(name: str):
    if name in _STUDIES:
        from . import studies

        return getattr(studies, name)
    raise AttributeError(f"module 'hydrocosim' has no attribute {name!r}")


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
