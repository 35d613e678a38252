"""The generic co-simulation master: simulators (FMUs through fmpy), connections and their
checks, coupling algorithms (Jacobi, Gauss-Seidel, input extrapolation), manipulators,
observers, stop conditions and the execution that wires them (libcosim's roles, one module
each). Nothing here knows what the blocks are: the unit's layer (:mod:`hydrocosim.unit`)
hands over its block names, connections and derivative pairs as data; the transfer order
comes from the FMUs' declared direct feedthrough (:mod:`.ordering`).
"""

from .algorithms import (
    CouplingAlgorithm,
    GaussSeidelAlgorithm,
    JacobiAlgorithm,
    make_algorithm,
)
from .connections import Connection, VariableRef, check_connections, check_interface
from .execution import Execution, RunResult
from .fmu_simulator import FMUSimulator
from .manipulators import Manipulator, Schedule, ScheduleManipulator
from .model import ModelInfo, VariableInfo, read_model_info
from .observers import Observer, TimeSeriesObserver
from .ordering import AlgebraicLoopError, output_dependencies, transfer_order
from .simulator import Simulator
from .stopping import StopCondition, ThresholdStop

__all__ = [
    "AlgebraicLoopError",
    "Connection",
    "CouplingAlgorithm",
    "Execution",
    "FMUSimulator",
    "GaussSeidelAlgorithm",
    "JacobiAlgorithm",
    "Manipulator",
    "ModelInfo",
    "Observer",
    "RunResult",
    "Schedule",
    "ScheduleManipulator",
    "Simulator",
    "StopCondition",
    "ThresholdStop",
    "TimeSeriesObserver",
    "VariableInfo",
    "VariableRef",
    "check_connections",
    "check_interface",
    "make_algorithm",
    "output_dependencies",
    "read_model_info",
    "transfer_order",
]
