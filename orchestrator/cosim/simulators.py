"""Simulators: the FMUs as the master sees them (libcosim's *slave* role), under one name.

The pieces live in modules of their own, and every name stays importable from here:

* :mod:`~hydrocosim.cosim.simulator` — :class:`Simulator`, the interface the coupling
  algorithms use, and :data:`ParameterValue`;
* :mod:`~hydrocosim.cosim.fmu_simulator` — :class:`FMUSimulator`, the adapter over fmpy;
* :mod:`~hydrocosim.cosim.fmi_logging` — an instance's log and the routing of its messages
  through fmpy's logger proxy;
* :mod:`~hydrocosim.cosim.fmu_library` — extracting an FMU and loading its library;
* :mod:`~hydrocosim.cosim.pythonfmu_host` — what a pythonfmu FMU does to ``sys.path``;
* :mod:`~hydrocosim.cosim.fmu_cache` — :class:`FMUCache`: FMUs loaded once per process.
"""

from __future__ import annotations

from .fmi_logging import STATUS_NAMES, FMULog
from .fmu_cache import (
    CachedFMUSimulator,
    FMUCache,
    LoadedFMU,
    file_digest,
    process_fmu_cache,
)
from .fmu_library import load_fmu
from .fmu_simulator import FMUSimulator
from .simulator import ParameterValue, Simulator

__all__ = [
    "STATUS_NAMES",
    "CachedFMUSimulator",
    "FMUCache",
    "FMULog",
    "FMUSimulator",
    "LoadedFMU",
    "ParameterValue",
    "Simulator",
    "file_digest",
    "load_fmu",
    "process_fmu_cache",
]
