"""Rotordynamics of the shaft: Campbell diagram, critical speeds, stability and unbalance
response against rotation speed (``hydrocosim rotor``).

:func:`rotor_analysis` linearises the shaft of a parameter set at each rotation speed
(:mod:`hydrocosim.fmus.physics.rotor_linear`: rotation held, lateral DOFs, static equilibrium)
and returns a :class:`RotorAnalysis`: a table (``.frame``), the critical speeds (damped natural
frequency = 1x rotation), the onset speed of instability if any, and figures in the manner of
ROSS (``plot_campbell``, ``plot_stability``, ``plot_unbalance_response``, each taking an
optional figure and returning it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from hydrocosim.fmus.physics import rotor_linear as rl
from hydrocosim.fmus.physics.parameters import parameter_values
from hydrocosim.fmus.physics.shafting import ShaftingParameters
from hydrocosim.fmus.physics.turbine import SurfaceCluster

from ..phases import CRITICAL_SPEEDS, phase
from ..results import atomic_write

if TYPE_CHECKING:  # matplotlib is imported by the plot methods only
    from matplotlib.figure import Figure

DEFAULT_SPEEDS = "0:3:151"
"""Default speed grid START:STOP:N [pu]: standstill to beyond the runaway speed (2.68)."""
ONSET_TOLERANCE = 1e-9
"""Log decrements above -1e-9 count as stable (the finite-difference noise of an undamped
shaft)."""
WHIRLS = ("forward", "backward")
PREFIX = {"forward": "fw", "backward": "bw"}
MM = 1e3
RPM = rl.RPM
"""rad/s → r/min."""


def parse_speeds(text: str) -> np.ndarray:
    """Speeds [pu] from ``START:STOP:N`` (N equally spaced values, ends included), e.g.
    ``0:2:101``; ``ValueError`` naming what was expected otherwise."""
    parts = text.split(":")
    expected = "expected START:STOP:N with 0 <= START < STOP (pu of rated) and integer N >= 2"
    try:
        if len(parts) != 3:
            raise ValueError
        start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ValueError(f"{expected}, got {text!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop) and 0.0 <= start < stop and n >= 2):
        raise ValueError(f"{expected}, got {text!r}")
    if n > 100_000:
        raise ValueError(f"expected N <= 100000 speeds, got {n}")
    return np.linspace(start, stop, n)


@dataclass(frozen=True)
class CriticalSpeed:
    """A rotation speed at which a damped natural frequency equals the rotation frequency."""

    whirl: str
    """``forward`` (excited by unbalance) or ``backward``."""
    speed: float
    """Rotation speed X [pu]."""
    omega: float
    """Rotation speed [rad/s]; equal to the damped natural frequency there."""
    log_decrement: float
    """Logarithmic decrement of the mode at that speed [-]."""
    damping_ratio: float
    """Damping ratio of the mode at that speed [-]."""

    @property
    def rpm(self) -> float:
        """Rotation speed [r/min]."""
        return self.omega * RPM

    @property
    def frequency_hz(self) -> float:
        """Damped natural frequency = rotation frequency [Hz]."""
        return self.omega / (2.0 * math.pi)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready record with units in the keys."""
        return {
            "whirl": self.whirl,
            "speed_pu": self.speed,
            "omega_rad_s": self.omega,
            "rpm": self.rpm,
            "frequency_hz": self.frequency_hz,
            "log_decrement": self.log_decrement,
            "damping_ratio": self.damping_ratio,
        }


def _row(shaft: rl.LinearShaft) -> dict[str, float]:
    fw, bw = rl.whirl_modes(shaft)
    z = shaft.response()
    rx, ry, rr = rl.orbit_amplitudes(z)
    ux, uy, ur = rl.orbit_amplitudes(z + shaft.runner_offset)
    row: dict[str, float] = {
        "speed_pu": shaft.speed,
        "omega_rad_s": shaft.omega,
        "flow_pu": shaft.flow_pu,
        "head_pu": shaft.head_pu,
        "x0_m": shaft.equilibrium[0],
        "y0_m": shaft.equilibrium[1],
    }
    for name, mode in (("fw", fw), ("bw", bw)):
        row[f"{name}_frequency_rad_s"] = mode.frequency
        row[f"{name}_frequency_hz"] = mode.frequency / (2.0 * math.pi)
        row[f"{name}_real_1_s"] = mode.eigenvalue.real
        row[f"{name}_damping_ratio"] = mode.damping_ratio
        row[f"{name}_log_decrement"] = mode.log_decrement
        row[f"{name}_forward_fraction"] = mode.forward_fraction
    row.update(
        {
            "force_x_n": abs(shaft.forcing[0]),
            "rotor_x_amplitude_mm": rx * MM,
            "rotor_y_amplitude_mm": ry * MM,
            "rotor_amplitude_mm": rr * MM,
            "rotor_phase_deg": math.degrees(np.angle(z[0])),
            "runner_x_amplitude_mm": ux * MM,
            "runner_y_amplitude_mm": uy * MM,
            "runner_amplitude_mm": ur * MM,
        }
    )
    return row


@dataclass
class RotorAnalysis:
    """Result of :func:`rotor_analysis`."""

    parameter_set: str
    """Named parameter set."""
    overrides: dict[str, float]
    """Single-parameter overrides on top of it."""
    hydraulics: rl.Hydraulics
    """Flow and head against speed (:data:`rotor_linear.Hydraulics`)."""
    omega_r: float
    """Rated rotation speed [rad/s]."""
    frame: pd.DataFrame
    """One row per speed: modes (``fw_``/``bw_`` frequency [rad/s, Hz], real part [1/s],
    damping ratio, log decrement, forward fraction) and the steady 1x unbalance response
    (rotor and runner amplitudes [mm]: x, y and the orbit's semi-major axis)."""
    critical_speeds: list[CriticalSpeed]
    """Crossings of the damped natural frequencies with the 1x line, in speed order."""
    instability_onset: float | None
    """Lowest speed [pu] at which a mode's log decrement turns negative; None if stable over
    the whole range."""
    runaway_speed: float
    """Runaway speed [pu] marked on the plots."""
    runaway_source: str
    """Where :attr:`runaway_speed` comes from."""
    unbalance_peak: tuple[float, float] = (math.nan, math.nan)
    """Speed [pu] and rotor amplitude [mm] of the largest 1x unbalance response."""
    notes: list[str] = field(default_factory=list)

    @property
    def speeds(self) -> np.ndarray:
        """Rotation speeds of the table [pu]."""
        return self.frame["speed_pu"].to_numpy()

    def forward_critical_speed(self) -> CriticalSpeed | None:
        """The lowest forward critical speed (the one unbalance excites), if any."""
        return next((c for c in self.critical_speeds if c.whirl == "forward"), None)

    def rated(self) -> dict[str, float]:
        """Modes and 1x response at rated speed (X = 1), linearised there."""
        return _row(rl.linearise(_model(self.parameter_set, self.overrides), 1.0, self.hydraulics))

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary: critical speeds, onset, runaway, rated modes and response."""
        frame = self.frame
        low = frame[["fw_log_decrement", "bw_log_decrement"]].min(axis=1)
        k = int(np.argmin(low.to_numpy()))
        rated = self.rated()
        return {
            "parameter_set": self.parameter_set,
            "overrides": dict(self.overrides),
            "hydraulics": self.hydraulics,
            "omega_r_rad_s": self.omega_r,
            "speeds_pu": [float(self.speeds[0]), float(self.speeds[-1]), len(self.speeds)],
            "critical_speeds": [c.as_dict() for c in self.critical_speeds],
            "instability_onset_pu": self.instability_onset,
            "min_log_decrement": float(low.iloc[k]),
            "min_log_decrement_speed_pu": float(frame["speed_pu"].iloc[k]),
            "rated_speed_pu": 1.0,
            "runaway_speed_pu": self.runaway_speed,
            "runaway_source": self.runaway_source,
            "unbalance_peak_speed_pu": self.unbalance_peak[0],
            "unbalance_peak_rotor_mm": self.unbalance_peak[1],
            "rated": rated,
            "rated_rotor_x_max_mm": (abs(rated["x0_m"]) * MM + rated["rotor_x_amplitude_mm"]),
            "notes": list(self.notes),
        }

    # -- figures (ROSS style: fig=None, returns the figure; :mod:`.rotor_plots`) ------------
    def plot_campbell(self, fig: Figure | None = None) -> Figure:
        """Campbell diagram: damped natural frequencies [Hz] of the forward and backward whirl
        against rotation speed [pu], the 1x line, the critical speeds, rated and runaway."""
        from .rotor_plots import plot_campbell

        return plot_campbell(self, fig)

    def plot_stability(self, fig: Figure | None = None) -> Figure:
        """Log decrement of both whirl modes against speed, with the instability onset."""
        from .rotor_plots import plot_stability

        return plot_stability(self, fig)

    def plot_unbalance_response(self, fig: Figure | None = None) -> Figure:
        """Steady 1x amplitude of rotor and runner [mm] and the rotor's phase against speed."""
        from .rotor_plots import plot_unbalance_response

        return plot_unbalance_response(self, fig)

    def label(self) -> str:
        """Parameter set, overrides and hydraulics, for titles."""
        extra = ", ".join(f"{k}={v:g}" for k, v in self.overrides.items())
        return f"{self.parameter_set}{', ' + extra if extra else ''}; hydraulics {self.hydraulics}"

    def save(self, out_dir: Path, plots: bool = True) -> dict[str, Path]:
        """Write ``campbell.csv``, ``critical_speeds.csv``, ``summary.json`` and (with
        ``plots``) ``campbell.png``, ``stability.png``, ``unbalance.png`` into ``out_dir``."""
        from ..results import write_json
        from .figures import save_figure

        out_dir = Path(out_dir)
        crit = pd.DataFrame([c.as_dict() for c in self.critical_speeds])
        files = {
            "table": atomic_write(
                out_dir / "campbell.csv", lambda p: self.frame.to_csv(p, index=False)
            ),
            "critical_speeds": atomic_write(
                out_dir / "critical_speeds.csv", lambda p: crit.to_csv(p, index=False)
            ),
            "summary": write_json(out_dir / "summary.json", self.summary()),
        }
        if plots:
            files["plot_campbell"] = save_figure(self.plot_campbell(), out_dir / "campbell.png")
            files["plot_stability"] = save_figure(self.plot_stability(), out_dir / "stability.png")
            files["plot_unbalance"] = save_figure(
                self.plot_unbalance_response(), out_dir / "unbalance.png"
            )
        return files


def shaft_parameters(
    parameter_set: str = "table1", overrides: Mapping[str, float] | None = None
) -> ShaftingParameters:
    """Shafting parameters of a named set with overrides (:class:`ParameterError` for an
    unknown set or name; overrides of other blocks' parameters are accepted and unused)."""
    values = parameter_values(parameter_set, dict(overrides or {}), block="Shafting")
    return ShaftingParameters.from_mapping(values)


@lru_cache(maxsize=16)
def _model_cached(parameter_set: str, items: tuple[tuple[str, float], ...]) -> Any:
    return rl.shaft_model(shaft_parameters(parameter_set, dict(items)))


def _model(parameter_set: str, overrides: Mapping[str, float]) -> Any:
    return _model_cached(parameter_set, tuple(sorted(overrides.items())))


def rotor_analysis(
    parameter_set: str = "table1",
    overrides: Mapping[str, float] | None = None,
    speeds: Sequence[float] | np.ndarray | str | None = None,
    hydraulics: rl.Hydraulics = "rated",
    runaway_speed: float | None = None,
) -> RotorAnalysis:
    """Linearise the shaft at every speed and find critical speeds and the instability onset.

    Parameters
    ----------
    parameter_set : str
        Named parameter set of ``parameters.toml``.
    overrides : mapping, optional
        Single-parameter overrides NAME -> value (catalogue units).
    speeds : sequence of float or str, optional
        Rotation speeds [pu of rated], or ``START:STOP:N``; default :data:`DEFAULT_SPEEDS`.
    hydraulics : {"rated", "affinity"}
        Flow and head against speed: held at rated, or Q = X, H = X^2.
    runaway_speed : float, optional
        Runaway speed [pu] to mark; default the zero-torque line at full opening and rated
        head of the set's turbine (:func:`rotor_linear.runaway_speed`).

    Returns
    -------
    RotorAnalysis
    """
    overrides = {k: float(v) for k, v in (overrides or {}).items()}
    grid = parse_speeds(speeds or DEFAULT_SPEEDS) if isinstance(speeds, str | None) else speeds
    grid = np.asarray(grid, dtype=float)
    if grid.ndim != 1 or grid.size < 2 or not np.all(np.diff(grid) > 0) or grid[0] < 0.0:
        raise ValueError("speeds: expected at least two increasing rotation speeds >= 0 pu")
    rl.hydraulic_point(1.0, hydraulics)  # checks the name
    model = _model(parameter_set, overrides)
    shafts = [rl.linearise(model, float(s), hydraulics) for s in grid]
    frame = pd.DataFrame([_row(s) for s in shafts])
    omega_r = model.params.omega_r

    def mode(s: float) -> tuple[rl.WhirlMode, rl.WhirlMode]:
        return rl.whirl_modes(rl.linearise(model, s, hydraulics))

    critical: list[CriticalSpeed] = []
    for k, whirl in enumerate(WHIRLS):
        col = f"{PREFIX[whirl]}_frequency_rad_s"
        gap = frame[col].to_numpy() - grid * omega_r

        def residual(s: float, k: int = k) -> float:
            return mode(s)[k].frequency - s * omega_r

        for s in rl.crossings(grid, gap, residual):
            m = mode(s)[k]
            critical.append(CriticalSpeed(whirl, s, s * omega_r, m.log_decrement, m.damping_ratio))
    critical.sort(key=lambda c: c.speed)
    low = frame[["fw_log_decrement", "bw_log_decrement"]].min(axis=1).to_numpy() + ONSET_TOLERANCE
    onset = None
    if low[0] < 0.0:
        onset = float(grid[0])
    else:
        roots = rl.crossings(
            grid,
            low,
            lambda s: min(m.log_decrement for m in mode(s)) + ONSET_TOLERANCE,
        )
        onset = roots[0] if roots else None
    if runaway_speed is None:
        runner = SurfaceCluster.from_mapping(
            parameter_values(parameter_set, overrides, block="PenstockTurbine")
        )
        runaway, source = (
            rl.runaway_speed(runner),
            "zero-torque line of the turbine (Eq. 28) at full opening and rated head",
        )
    else:
        runaway, source = float(runaway_speed), "given"
    amp = frame["rotor_amplitude_mm"].to_numpy()
    j = int(np.argmax(amp))
    peak = (float(grid[j]), float(amp[j]))
    if 0 < j < grid.size - 1:
        from scipy.optimize import minimize_scalar  # here: a run reads its speeds from disk

        best = minimize_scalar(
            lambda s: -_row(rl.linearise(model, s, hydraulics))["rotor_amplitude_mm"],
            bounds=(float(grid[j - 1]), float(grid[j + 1])),
            method="bounded",
            options={"xatol": 1e-7},
        )
        peak = (float(best.x), float(-best.fun))
    notes = [
        "rotation held (theta = omega t); lateral DOFs linearised about the static equilibrium "
        "by central differences of ShaftingModel.lateral_forces averaged over a revolution",
        "the 1x pressure-pulsation stiffness k_w H cos(theta + xi) averages to zero and is left "
        "out of the linear model (parametric excitation)",
        f"flow and head against speed: {hydraulics} "
        + ("(Q = H = 1 at every speed)" if hydraulics == "rated" else "(Q = X, H = X^2)"),
    ]
    return RotorAnalysis(
        parameter_set=parameter_set,
        overrides=overrides,
        hydraulics=hydraulics,
        omega_r=omega_r,
        frame=frame,
        critical_speeds=critical,
        instability_onset=onset,
        runaway_speed=runaway,
        runaway_source=source,
        unbalance_peak=peak,
        notes=notes,
    )


@lru_cache(maxsize=16)
def _critical_cached(
    parameter_set: str, items: tuple[tuple[str, float], ...]
) -> tuple[CriticalSpeed, ...]:
    from dataclasses import asdict

    from . import critical_cache

    speeds = "0:3:31"
    values = asdict(shaft_parameters(parameter_set, dict(items)))
    name = critical_cache.key({**values, "speeds": speeds, "hydraulics": "rated"})
    kept = critical_cache.load(name)
    if kept is not None:
        return tuple(CriticalSpeed(**r) for r in kept)
    with phase(CRITICAL_SPEEDS, f"critical speeds of the shaft of {parameter_set}"):
        found = tuple(rotor_analysis(parameter_set, dict(items), speeds).critical_speeds)
    critical_cache.store(name, [asdict(c) for c in found])
    return found


def critical_speeds(
    parameter_set: str = "table1", overrides: Mapping[str, float] | None = None
) -> tuple[CriticalSpeed, ...]:
    """Critical speeds of a parameter set over 0–3 pu at rated flow and head (for the run plots
    and summaries; computed once per set of parameter values and kept on disk,
    :mod:`.critical_cache`)."""
    items = tuple(sorted((k, float(v)) for k, v in (overrides or {}).items()))
    return _critical_cached(parameter_set, items)


def format_rotor_summary(analysis: RotorAnalysis) -> str:
    """Human-readable lines: critical speeds, stability, rated modes and response."""
    s = analysis.summary()
    r = s["rated"]
    lines = [f"rotor of {analysis.label()}, speeds {s['speeds_pu'][0]:g}–{s['speeds_pu'][1]:g} pu"]
    for c in analysis.critical_speeds:
        lines.append(
            f"  {c.whirl:8s} critical speed {c.speed:.4f} pu = {c.omega:.4f} rad/s = "
            f"{c.rpm:.2f} r/min ({c.frequency_hz:.4f} Hz), log decrement {c.log_decrement:.4f}"
        )
    if not analysis.critical_speeds:
        lines.append("  no critical speed in the range")
    onset = s["instability_onset_pu"]
    lines.append(
        "  stable over the range, min log decrement "
        f"{s['min_log_decrement']:.4f} at {s['min_log_decrement_speed_pu']:.3g} pu"
        if onset is None
        else f"  instability onset at {onset:.4f} pu"
    )
    lines.append(
        f"  rated: forward {r['fw_frequency_rad_s']:.4f} rad/s (log decrement "
        f"{r['fw_log_decrement']:.4f}), backward {r['bw_frequency_rad_s']:.4f} rad/s "
        f"({r['bw_log_decrement']:.4f}); eigenvalues {r['fw_real_1_s']:.4f} ± "
        f"{r['fw_frequency_rad_s']:.4f}j, {r['bw_real_1_s']:.4f} ± {r['bw_frequency_rad_s']:.4f}j"
    )
    lines.append(
        f"  rated 1x unbalance response: rotor {r['rotor_amplitude_mm']:.4f} mm (max |x1| with "
        f"the static offset {s['rated_rotor_x_max_mm']:.4f} mm), runner "
        f"{r['runner_amplitude_mm']:.4f} mm"
    )
    lines.append(
        f"  largest 1x response {s['unbalance_peak_rotor_mm']:.3f} mm at "
        f"{s['unbalance_peak_speed_pu']:.4f} pu; runaway {s['runaway_speed_pu']:.4f} pu "
        f"({s['runaway_source']})"
    )
    return "\n".join(lines)
