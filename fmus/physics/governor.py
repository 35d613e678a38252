"""PID governor in integrated form and electro-hydraulic servomotor (Eq. 6-7; docs/model.md,
Governor and servomotor), and the prescribed guide-vane closure laws of section 5 (docs/model.md,
Closure laws).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

from .parameters import limits
from .text_fields import parse_number, split_fields, strip


def pid_output(
    speed_deviation: float,
    speed_integral: float,
    acceleration: float,
    k_p: float,
    k_i: float,
    k_d: float,
) -> float:
    """Regulator output u = -k_p x - k_i z - k_d dx/dt [pu] (Eq. 7 integrated once, docs/model.md,
    Repairs G7).

    Parameters
    ----------
    speed_deviation : x, relative speed deviation [pu]
    speed_integral : z = integral of x dt [pu s]
    acceleration : dx/dt, the exchanged angular acceleration [1/s]
    """
    return -k_p * speed_deviation - k_i * speed_integral - k_d * acceleration


def servo_rate(regulator_output: float, opening_deviation: float, T_y: float) -> float:
    """Servomotor opening rate dy/dt = (u - y)/T_y (Eq. 6) [1/s]."""
    return (regulator_output - opening_deviation) / T_y


def governor_derivatives(
    z: float,
    y: float,
    speed_deviation: float,
    acceleration: float,
    k_p: float,
    k_i: float,
    k_d: float,
    T_y: float,
) -> tuple[float, float]:
    """Time derivatives (dz/dt, dy/dt) of the PID integral and the servo opening deviation."""
    u = pid_output(speed_deviation, z, acceleration, k_p, k_i, k_d)
    return speed_deviation, servo_rate(u, y, T_y)


def governor_exact_step(
    z: float,
    y: float,
    speed_deviation: float,
    acceleration: float,
    k_p: float,
    k_i: float,
    k_d: float,
    T_y: float,
    dt: float,
) -> tuple[float, float]:
    """(z, y) after ``dt`` with speed and acceleration held: the exact solution of Eq. 6-7.

    With x and dx/dt constant, z grows linearly, u(s) = u0 + u1 s with u0 = u(0) and
    u1 = -k_i x, and the servo lag has the closed form
    y(s) = u0 + u1 (s - T_y) + (y0 - u0 + u1 T_y) exp(-s/T_y)
    (an exponential integrator: exact for any step, so no substep is needed).
    """
    u0 = pid_output(speed_deviation, z, acceleration, k_p, k_i, k_d)
    u1 = -k_i * speed_deviation
    decay = math.exp(-dt / T_y)
    y_new = u0 + u1 * (dt - T_y) + (y - u0 + u1 * T_y) * decay
    return z + speed_deviation * dt, y_new


@dataclass(frozen=True)
class ClosureLaw:
    """Guide-vane closure law: opening piecewise linear through (time, opening) points.

    Before the first point the opening is the first value; after the last, the last value
    (0 for a full closure). The paper's two-stage laws have three points, the three-stage laws
    four (Tables 2-3).
    """

    times: tuple[float, ...]
    """Times of the points [s], strictly increasing."""
    openings: tuple[float, ...]
    """Openings at the points [pu], in [0, 1]."""

    def __post_init__(self) -> None:
        if len(self.times) != len(self.openings) or len(self.times) < 1:
            raise ValueError("closure law needs as many times as openings, at least one point")
        if len(self.times) > (n := limits().law_points):
            raise ValueError(f"closure law has more than {n} points")
        if not all(math.isfinite(t) for t in self.times):
            raise ValueError(f"closure law times must be finite, got {list(self.times)}")
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ValueError(f"closure law times must increase strictly, got {list(self.times)}")
        if any(not 0.0 <= y <= 1.0 for y in self.openings):
            raise ValueError(f"closure law openings must lie in [0, 1], got {list(self.openings)}")

    @classmethod
    def from_points(cls, points: Sequence[Sequence[float]]) -> ClosureLaw:
        """Law from a sequence of (time, opening) pairs."""
        return cls(tuple(float(p[0]) for p in points), tuple(float(p[1]) for p in points))

    @classmethod
    def parse(cls, text: str) -> ClosureLaw:
        """Law from the FMU string form ``"t0 y0; t1 y1; ..."``, read as the native FMUs read
        it (:mod:`.text_fields`)."""
        points: list[tuple[float, float]] = []
        for item in text.split(";"):
            if strip(item):
                parts = split_fields(item)
                if len(parts) != 2:
                    raise ValueError(f"closure law point {strip(item)!r} is not 'time opening'")
                t, y = (parse_number(p, "closure law") for p in parts)
                if len(points) == (n := limits().law_points):
                    raise ValueError(f"closure law has more than {n} points")
                points.append((t, y))
        return cls.from_points(points)

    def to_text(self) -> str:
        """The FMU string form ``"t0 y0; t1 y1; ..."`` (round-trips with :meth:`parse`)."""
        return "; ".join(
            f"{t:.17g} {y:.17g}" for t, y in zip(self.times, self.openings, strict=True)
        )

    def opening(self, t: float) -> float:
        """Opening Y(t) [pu]."""
        times = self.times
        if t <= times[0]:
            return self.openings[0]
        if t >= times[-1]:
            return self.openings[-1]
        i = bisect.bisect_right(times, t) - 1
        t0, t1 = times[i], times[i + 1]
        y0, y1 = self.openings[i], self.openings[i + 1]
        return y0 + (y1 - y0) * (t - t0) / (t1 - t0)

    def slope(self, t: float) -> float:
        """dY/dt at t [1/s], the slope of the segment that starts at or before t (0 outside)."""
        times = self.times
        if t < times[0] or t >= times[-1]:
            return 0.0
        i = bisect.bisect_right(times, t) - 1
        return (self.openings[i + 1] - self.openings[i]) / (times[i + 1] - times[i])

    def closing_time(self) -> float:
        """Time of the last point, T_close [s]."""
        return self.times[-1]

    def crossing_times(self, level: float) -> list[float]:
        """Times at which the opening passes ``level`` (for the turbine region switches)."""
        out = []
        for (t0, y0), (t1, y1) in zip(
            zip(self.times, self.openings, strict=True),
            zip(self.times[1:], self.openings[1:], strict=True),
            strict=False,
        ):
            if (y0 - level) * (y1 - level) < 0.0:
                out.append(t0 + (level - y0) * (t1 - t0) / (y1 - y0))
        return out
