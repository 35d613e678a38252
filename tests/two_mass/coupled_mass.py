"""Mass 2 of the two-mass oscillator, as a pythonfmu FMU: a mass coupled to mass 1 through a
spring-damper (and, if k2 > 0, on a spring to the other wall).

    m2 x2'' = -k2 x2 - F,    F = kc (x2 - x1) + dc (v2 - v1)

The inputs are the position ``x1`` [m] and velocity ``v1`` [m/s] of mass 1; the outputs are
``x2`` [m], ``v2`` [m/s] and the coupling force on mass 1, ``F`` [N], which depends on the
inputs directly (direct feedthrough). Over a communication step the inputs are held and the
state advances by RK4 with ``substeps`` equal substeps. Built by
``tests/test_generic_master.py``; nothing here knows of hydrocosim.
"""

from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from structure import declare_dependencies

FEEDTHROUGH = {"x2": (), "v2": (), "F": ("x1", "v1")}
"""Direct dependencies of the outputs: F on the inputs, x2 and v2 none (states)."""


class CoupledMass(Fmi2Slave):
    description = "Mass coupled through a spring-damper; outputs the coupling force"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m2, self.k2, self.kc, self.dc, self.x0, self.v0 = 1.0, 0.0, 1.0, 0.0, 0.0, 0.0
        self.substeps = 20
        self.x1, self.v1 = 0.0, 0.0
        self.x2, self.v2 = 0.0, 0.0
        for name in ("m2", "k2", "kc", "dc", "x0", "v0"):
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
            )
        self.register_variable(Real("x1", causality=Fmi2Causality.input))
        self.register_variable(Real("v1", causality=Fmi2Causality.input))
        for name in ("x2", "v2"):
            self.register_variable(
                Real(name, causality=Fmi2Causality.output, initial=Fmi2Initial.exact)
            )
        self.register_variable(
            Real(
                "F",
                causality=Fmi2Causality.output,
                initial=Fmi2Initial.exact,
                getter=lambda: self._force(self.x2, self.v2),
            )
        )

    def _start(self):
        self.x2, self.v2 = self.x0, self.v0

    def enter_initialization_mode(self):
        self._start()

    def exit_initialization_mode(self):
        self._start()

    def _force(self, x, v):
        return self.kc * (x - self.x1) + self.dc * (v - self.v1)

    def _rate(self, x, v):
        return v, (-self.k2 * x - self._force(x, v)) / self.m2

    def do_step(self, current_time, step_size):
        h = step_size / self.substeps
        x, v = self.x2, self.v2
        for _ in range(self.substeps):
            a1, b1 = self._rate(x, v)
            a2, b2 = self._rate(x + 0.5 * h * a1, v + 0.5 * h * b1)
            a3, b3 = self._rate(x + 0.5 * h * a2, v + 0.5 * h * b2)
            a4, b4 = self._rate(x + h * a3, v + h * b3)
            x += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            v += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        self.x2, self.v2 = x, v
        return True

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        return declare_dependencies(root, [v.name for v in self.vars.values()], FEEDTHROUGH)
