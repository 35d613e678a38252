"""Mass 1 of the two-mass oscillator, as a pythonfmu FMU: a mass on a spring to the wall.

    m1 x1'' = -k1 x1 + F

``F`` [N] is an input (the coupling force, from the other FMU); the outputs are the position
``x1`` [m] and the velocity ``v1`` [m/s]. Over a communication step the input is held and the
state advances by RK4 with ``substeps`` equal substeps. Built by ``tests/test_generic_master.py``;
nothing here knows of hydrocosim.
"""

from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from structure import declare_dependencies

FEEDTHROUGH = {"x1": (), "v1": ()}
"""Direct dependencies of the outputs: none (states)."""


class WallMass(Fmi2Slave):
    description = "Mass on a spring to the wall, driven by an input force"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m1, self.k1, self.x0, self.v0 = 1.0, 1.0, 0.0, 0.0
        self.substeps = 20
        self.F = 0.0
        self.x1, self.v1 = 0.0, 0.0
        for name in ("m1", "k1", "x0", "v0"):
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
            )
        self.register_variable(Real("F", causality=Fmi2Causality.input))
        for name in ("x1", "v1"):
            self.register_variable(
                Real(name, causality=Fmi2Causality.output, initial=Fmi2Initial.exact)
            )

    def _start(self):
        self.x1, self.v1 = self.x0, self.v0

    def enter_initialization_mode(self):
        self._start()

    def exit_initialization_mode(self):
        self._start()

    def _rate(self, x, v):
        return v, (-self.k1 * x + self.F) / self.m1

    def do_step(self, current_time, step_size):
        h = step_size / self.substeps
        x, v = self.x1, self.v1
        for _ in range(self.substeps):
            a1, b1 = self._rate(x, v)
            a2, b2 = self._rate(x + 0.5 * h * a1, v + 0.5 * h * b1)
            a3, b3 = self._rate(x + 0.5 * h * a2, v + 0.5 * h * b2)
            a4, b4 = self._rate(x + h * a3, v + h * b3)
            x += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            v += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        self.x1, self.v1 = x, v
        return True

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        return declare_dependencies(root, [v.name for v in self.vars.values()], FEEDTHROUGH)
