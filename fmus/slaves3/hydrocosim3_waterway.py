"""FMI 3.0 shell of a plant's Waterway: registers the variables of
:mod:`hydrocosim.fmus.interface` with pythonfmu3 and leaves the rest to
:class:`~hydrocosim.fmus.waterway_shell.WaterwayCore` (as the FMI 2.0 shell does)."""

from __future__ import annotations

from pythonfmu3 import Fmi3Slave

from hydrocosim.fmus.fmi3_support import Fmi3Logging, register_interface, register_units
from hydrocosim.fmus.interface import AUTHOR, DESCRIPTIONS, MODEL_VERSION
from hydrocosim.fmus.waterway_shell import WaterwayCore


class Waterway(WaterwayCore, Fmi3Logging, Fmi3Slave):
    """Headrace tunnel, surge tank and manifold shared by the units of a plant."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = DESCRIPTIONS["Waterway"]
        self.author = AUTHOR
        self.version = MODEL_VERSION
        register_interface(self, "Waterway")
        register_units(self)
        self.setup_core()
