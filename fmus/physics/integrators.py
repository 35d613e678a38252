"""Fixed-step explicit integration used inside the FMUs: RK4 with substeps of at most 5 ms
(docs/model.md, Numerical properties)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from .parameters import limits

Derivative = Callable[[float, Sequence[float]], Sequence[float]]


def rk4_step(f: Derivative, t: float, y: Sequence[float], h: float) -> list[float]:
    """One classical Runge-Kutta step of size h for y' = f(t, y)."""
    n = len(y)
    k1 = f(t, y)
    y2 = [y[i] + 0.5 * h * k1[i] for i in range(n)]
    k2 = f(t + 0.5 * h, y2)
    y3 = [y[i] + 0.5 * h * k2[i] for i in range(n)]
    k3 = f(t + 0.5 * h, y3)
    y4 = [y[i] + h * k3[i] for i in range(n)]
    k4 = f(t + h, y4)
    h6 = h / 6.0
    return [y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(n)]


def substeps(step: float, max_substep: float) -> tuple[int, float]:
    """Number and size of equal substeps no larger than ``max_substep`` covering ``step``;
    ``ValueError`` for as many as :attr:`~.parameters.Limits.substeps` or more (the native
    kernel's ``hc_substeps`` refuses the same)."""
    if step <= 0.0:
        return 0, 0.0
    x = step / max_substep - 1e-9
    if not x <= limits().substeps - 1:  # ceil(x) < the limit; NaN too
        raise ValueError(
            f"substep {max_substep:.6g} s gives too many substeps for a step of {step:.6g} s"
        )
    n = max(1, math.ceil(x))
    return n, step / n


def rk4_integrate(
    f: Derivative, t: float, y: Sequence[float], step: float, max_substep: float
) -> list[float]:
    """Integrate y' = f(t, y) over ``step`` with equal RK4 substeps of at most ``max_substep``."""
    n, h = substeps(step, max_substep)
    out = list(y)
    for i in range(n):
        out = rk4_step(f, t + i * h, out, h)
    return out
