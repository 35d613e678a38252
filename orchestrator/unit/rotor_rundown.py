"""A run-down of the shaft alone through its critical speed: the rotation ramped down at a
constant deceleration, the hydraulic forcing held, the full nonlinear reference forces
(the check of the Campbell diagram's critical speed, docs/rotordynamics.md)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hydrocosim.fmus.physics import rotor_linear as rl

from .rotor import _model


@dataclass(frozen=True)
class RunDown:
    """A run-down of the shaft alone through its critical speed (:func:`run_down`)."""

    time: np.ndarray
    """Time [s]."""
    omega: np.ndarray
    """Rotation speed [rad/s]."""
    x1: np.ndarray
    """Rotor displacement x1 [m]."""
    y1: np.ndarray
    """Rotor displacement y1 [m]."""
    omega_r: float
    """Rated speed [rad/s]."""

    @property
    def peak(self) -> tuple[float, float, float]:
        """Time [s], speed [pu] and radial amplitude [m] of the largest rotor displacement."""
        r = np.hypot(self.x1, self.y1)
        k = int(np.argmax(r))
        return float(self.time[k]), float(self.omega[k] / self.omega_r), float(r[k])


def run_down(
    parameter_set: str = "table1",
    overrides: Mapping[str, float] | None = None,
    start: float = 0.65,
    stop: float = 0.25,
    rate: float = 0.01,
    flow_pu: float = 1.0,
    head_pu: float = 1.0,
    step: float = 0.01,
) -> RunDown:
    """The shaft alone, its rotation ramped down at a constant rate, hydraulic forcing held.

    theta = w0 t - rate t^2/2 from X = ``start`` to ``stop`` [pu]; the lateral Lagrange
    equations M_s x1'' = R_x + U_e sin(theta) theta'' (y1 alike, docs/model.md, Equations of
    motion) are integrated by RK4 with ``step`` [s] and the full nonlinear reference forces at
    flow ``flow_pu`` and head ``head_pu`` [pu], from the linear steady 1x response at ``start``.

    Parameters
    ----------
    rate : float
        Angular deceleration a > 0 [rad/s^2].
    """
    if not (0.0 < stop < start and rate > 0.0 and step > 0.0):
        raise ValueError("run_down: expected 0 < stop < start [pu], rate > 0, step > 0")
    from hydrocosim.fmus.physics.integrators import rk4_step

    model = _model(parameter_set, {k: float(v) for k, v in (overrides or {}).items()})
    wr = model.params.omega_r
    w0 = start * wr

    def f(t: float, s: Sequence[float]) -> list[float]:
        theta, w = w0 * t - 0.5 * rate * t * t, w0 - rate * t
        rx, ry = model.lateral_forces(theta, w, s[0], s[1], s[2], s[3], flow_pu, head_pu)
        xdd, ydd = model.lateral_accelerations(rx, ry, -rate, math.cos(theta), math.sin(theta))
        return [s[2], s[3], xdd, ydd]

    shaft = rl.linearise(model, start)  # start state at rated flow and head: a guess
    z = shaft.response()
    s = [
        shaft.equilibrium[0] + z[0].real,
        shaft.equilibrium[1] + z[1].real,
        (1j * w0 * z[0]).real,
        (1j * w0 * z[1]).real,
    ]
    n = round((start - stop) * wr / rate / step)
    t = np.arange(n + 1) * step
    xs, ys = np.empty(n + 1), np.empty(n + 1)
    xs[0], ys[0] = s[0], s[1]
    for i in range(n):
        s = rk4_step(f, float(t[i]), s, step)
        xs[i + 1], ys[i + 1] = s[0], s[1]
    return RunDown(t, w0 - rate * t, xs, ys, wr)
