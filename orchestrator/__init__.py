"""hydrocosim master: couples the PenstockTurbine, GovernorServo and Shafting FMUs.

Roles (libcosim-like), one module each: :mod:`~orchestrator.simulators` (FMUs via fmpy),
:mod:`~orchestrator.algorithms` (Jacobi, Gauss–Seidel), :mod:`~orchestrator.manipulators`
(load schedule), :mod:`~orchestrator.observers` (recording), :mod:`~orchestrator.execution`
(the stepping loop); scenario files in :mod:`~orchestrator.scenario`, results and metrics in
:mod:`~orchestrator.results`, :mod:`~orchestrator.metrics`, :mod:`~orchestrator.summary`,
figures in :mod:`~orchestrator.plotting`, many runs in :mod:`~orchestrator.suite`, the command
line in :mod:`~orchestrator.cli`.
"""

from .algorithms import GaussSeidelAlgorithm, JacobiAlgorithm, make_algorithm
from .connections import Connection, VariableRef, check_connections, unit_connections
from .errors import (
    FMUError,
    HydrocosimError,
    InvalidConnectionError,
    ModelError,
    RunInterrupted,
    ScenarioError,
)
from .execution import Execution, RunResult

__all__ = [
    "Connection",
    "Execution",
    "FMUError",
    "GaussSeidelAlgorithm",
    "HydrocosimError",
    "InvalidConnectionError",
    "JacobiAlgorithm",
    "ModelError",
    "RunInterrupted",
    "RunResult",
    "ScenarioError",
    "VariableRef",
    "check_connections",
    "make_algorithm",
    "unit_connections",
]
