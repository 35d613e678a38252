"""Trivial pythonfmu FMU for the master-overhead benchmark (benchmarks/run.py): one real
input ``u``, one real output ``y``; ``do_step`` copies u to y and does nothing else."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class TrivialPy(Fmi2Slave):
    """y = u at each step; no model cost."""

    author = "hydrocosim benchmarks"
    description = "Trivial FMU: one input, one output, do_step copies the input"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = self.u
        return True
