"""FMI 2.0 shell of a plant's Waterway (tunnel, surge tank, manifold; docs/plant.md): registers
the variables of :mod:`hydrocosim.fmus.interface` and leaves the rest to
:class:`~hydrocosim.fmus.waterway_shell.WaterwayCore`."""

from __future__ import annotations

from hydrocosim.fmus.fmi2_units import Fmi2SlaveWithUnits
from hydrocosim.fmus.interface import AUTHOR, DESCRIPTIONS, MODEL_VERSION
from hydrocosim.fmus.slave_support import register_interface
from hydrocosim.fmus.waterway_shell import WaterwayCore


class Waterway(WaterwayCore, Fmi2SlaveWithUnits):
    """Headrace tunnel, surge tank and manifold shared by the units of a plant."""

    description = DESCRIPTIONS["Waterway"]
    author = AUTHOR
    version = MODEL_VERSION

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_interface(self, "Waterway")
        self.setup_core()
