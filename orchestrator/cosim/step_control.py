"""Error-controlled communication steps: the settings and the step-size controller.

:class:`StepControl` holds what a user chooses: relative and absolute tolerances of the
exchanged signals and the smallest and largest communication step. :class:`StepController` is
the elementary controller of Hairer, Nørsett and Wanner (*Solving Ordinary Differential
Equations I*, 2nd ed., section II.4, eq. 4.13): after a step of size h whose error, relative to
the tolerance, is ``err``, the next step is

    h_new = h · min(fac_max, max(fac_min, safety · err^(−1/(q+1))))

where q + 1 is the order in h of the error estimate; a step with ``err > 1`` is rejected and
repeated with ``h_new``, and the step after a rejection does not grow (``fac_max = 1`` there).
MasterSim's master uses the same form with fac_min = 0.2, fac_max = 2 and safety 0.9. The error
estimate is either the coupling algorithm's input error (:meth:`~hydrocosim.cosim.algorithms.
CouplingAlgorithm.input_error`: the inputs held over the step against the values the
neighbours actually reached) or step doubling (MasterSim's Richardson test): see
docs/coupling.md.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

ERROR_ESTIMATES = ("inputs", "doubling")
"""The error estimates of :class:`StepControl` (docs/coupling.md, Error estimates)."""
DEFAULT_TOLERANCES: dict[str, tuple[float, float]] = {
    "inputs": (5e-4, 1e-6),
    "doubling": (1e-7, 5e-8),
}
"""(rtol, atol) of each error estimate where not given: the input error is a value held over
a step, the doubling difference a local error of one step, smaller by about a step's length
times a block's rate (docs/coupling.md, Tolerances)."""


@dataclass(frozen=True)
class StepControl:
    """Settings of error-controlled communication steps."""

    rtol: float = math.nan
    """Relative tolerance of the error estimate [-]: of each exchanged input (``"inputs"``),
    or of each exchanged output after a step (``"doubling"``); NaN: the estimate's default
    (:data:`DEFAULT_TOLERANCES`)."""
    atol: float = math.nan
    """Absolute tolerance of the error estimate, in each signal's own unit (NaN: the
    estimate's default)."""
    min_step: float = 1e-4
    """Smallest communication step [s]: a step this small is accepted whatever its error."""
    max_step: float = 0.1
    """Largest communication step [s]."""
    initial_step: float | None = None
    """First step [s]; default ``min(max_step, 10·min_step)``."""
    safety: float = 0.9
    """Safety factor of the step proposal."""
    fac_min: float = 0.2
    """Smallest ratio of a new step to the last one."""
    fac_max: float = 5.0
    """Largest ratio of a new step to the last one (1 after a rejection)."""
    error: str = "inputs"
    """The error estimate: ``"inputs"`` (each input held over the step against the values
    its source reached, one sweep a step) or ``"doubling"`` (each exchanged output after one
    step against two half steps, three sweeps a step; it also sees how nonlinearly a block
    answers an input it holds)."""

    def __post_init__(self) -> None:
        if self.error not in ERROR_ESTIMATES:
            raise ValueError(
                f"error must be one of {', '.join(ERROR_ESTIMATES)}, got {self.error!r}"
            )
        for name, default in zip(("rtol", "atol"), DEFAULT_TOLERANCES[self.error], strict=True):
            if isinstance(getattr(self, name), float) and math.isnan(getattr(self, name)):
                object.__setattr__(self, name, default)
        for name in ("rtol", "atol", "min_step", "max_step"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.rtol == 0.0 and self.atol == 0.0:
            raise ValueError("rtol and atol cannot both be 0")
        if not 0.0 < self.min_step <= self.max_step:
            raise ValueError(
                f"expected 0 < min_step <= max_step, got min_step {self.min_step} s, "
                f"max_step {self.max_step} s"
            )
        first = self.initial_step
        if first is not None and not self.min_step <= first <= self.max_step:
            raise ValueError(
                f"initial_step must lie in [min_step, max_step], got {first} s "
                f"([{self.min_step}, {self.max_step}] s)"
            )
        if not (0.0 < self.safety <= 1.0 and 0.0 < self.fac_min < 1.0 < self.fac_max):
            raise ValueError("expected 0 < safety <= 1, 0 < fac_min < 1 < fac_max")
        if self.error not in ERROR_ESTIMATES:
            raise ValueError(
                f"error must be one of {', '.join(ERROR_ESTIMATES)}, got {self.error!r}"
            )

    @property
    def first_step(self) -> float:
        """The first communication step [s]."""
        if self.initial_step is not None:
            return self.initial_step
        return min(self.max_step, 10.0 * self.min_step)

    def as_dict(self) -> dict[str, Any]:
        """The settings as a JSON-ready mapping."""
        return asdict(self)


class StepController:
    """Accepts or rejects a step from its relative error and proposes the next step."""

    def __init__(self, control: StepControl, order: float) -> None:
        if not order > 0.0:
            raise ValueError(f"the error estimate's order in h must be > 0, got {order}")
        self.control = control
        self.exponent = 1.0 / order
        """1/(q+1): the error estimate is O(h^(q+1))."""
        self._rejected = False  # the last judgement rejected a step

    def judge(self, error: float, step: float) -> tuple[bool, float]:
        """(accept, next step [s]) after a step of ``step`` [s] with relative ``error``
        (≤ 1 meets the tolerance; NaN counts as too large). A step at ``min_step`` is
        accepted whatever its error."""
        c = self.control
        ok = error <= 1.0
        if ok and error > 0.0:
            factor = c.safety * error ** (-self.exponent)
        elif ok:  # an exact step: grow as far as allowed
            factor = c.fac_max
        else:
            factor = c.safety * error ** (-self.exponent) if math.isfinite(error) else c.fac_min
        top = 1.0 if self._rejected else c.fac_max
        proposal = step * min(top, max(c.fac_min, factor))
        proposal = min(c.max_step, max(c.min_step, proposal))
        at_floor = step <= c.min_step * (1.0 + 1e-12)
        accept = ok or at_floor
        self._rejected = not ok and not at_floor
        return accept, proposal
