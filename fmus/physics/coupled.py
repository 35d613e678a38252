"""The coupled model as one ODE: the three blocks' equations assembled without co-simulation
(docs/model.md, Equations, Causality). Used as the monolithic reference and by the tests.

State vector: (q, z, y, speed, theta, x1, y1, dx1/dt, dy1/dt), with q the flow (Q), z the PID
integral, y the servo opening deviation, then the Shafting state. Discrete states: the turbine's
torque offset D and active region, changed only at region-switch events. The output order at a
communication point is the block dependency order: opening (state or law) -> torque, head
(turbine) -> angular acceleration (shafting).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from . import penstock, turbine
from .blocks import GovernorServoModel, PenstockTurbineModel, ShaftingBlock
from .characteristic import is_closed
from .characteristic_blocks import CharacteristicPenstockTurbineModel
from .formulation import Formulation, rated_value, to_per_unit
from .governor import ClosureLaw
from .suter import SuterTable

#: Output names of the coupled model, as ``Block.variable`` (the co-simulation's result columns).
OUTPUTS = (
    "PenstockTurbine.torque",
    "PenstockTurbine.flow",
    "PenstockTurbine.head",
    "GovernorServo.opening",
    "Shafting.speed",
    "Shafting.angular_acceleration",
    "Shafting.omega",
    "Shafting.theta",
    "Shafting.x1",
    "Shafting.y1",
    "Shafting.x2",
    "Shafting.y2",
    "Shafting.r1",
    "Shafting.r2",
    "Shafting.reaction_torque",
)


class CoupledSystem:
    """Right-hand side of the whole unit, built from the same block models as the FMUs."""

    def __init__(
        self,
        values: Mapping[str, float],
        formulation: Formulation,
        governor_mode: str,
        closure_law: ClosureLaw | None,
        load: Callable[[float], float],
        load_breakpoints: Sequence[float] = (),
        start_on_rated_orbit: bool = True,
        characteristic: SuterTable | None = None,
    ):
        """``load`` gives the load torque m_g(t) (M_g) [pu]; ``load_breakpoints`` are the times
        where it is not smooth (steps, ends of ramps), where the integration restarts.
        ``characteristic``: the turbine is that table's (the characteristic turbine, no region
        switches) instead of the surface cluster."""
        self.formulation = formulation
        self.runner = turbine.SurfaceCluster.from_mapping(values)
        """The runner's coefficients of Eq. 2 (catalogue values, as the FMU takes them)."""
        self.turbine = PenstockTurbineModel(values["T_w"], self.runner, formulation)
        self.characteristic = (
            None
            if characteristic is None
            else CharacteristicPenstockTurbineModel(characteristic, values["T_w"], formulation)
        )
        """The characteristic turbine, or None for the surface cluster."""
        self.governor = GovernorServoModel(
            values["k_p"],
            values["k_i"],
            values["k_d"],
            values["T_y"],
            formulation,
            governor_mode,
            closure_law,
        )
        self.shafting = ShaftingBlock(values, formulation, start_on_rated_orbit)
        self.load = load
        self.load_breakpoints = tuple(load_breakpoints)
        self.offset = 0.0
        self.region = turbine.opening_region(self.runner, rated_value(formulation))

    def initial_state(self) -> list[float]:
        """Rated steady state: (q, z, y) = rated and the shaft on its rated orbit."""
        return [self.turbine.flow, 0.0, 0.0, *self.shafting.state]

    def opening(self, t: float, s: Sequence[float]) -> float:
        """Guide-vane opening at t (servo state or closure law)."""
        return self.governor.opening_at(t, s[2])

    output_names = OUTPUTS
    """Names of the outputs of :meth:`evaluate` (the co-simulation's result columns)."""

    def evaluate(
        self, t: float, s: Sequence[float], inlet_head: float = penstock.RESERVOIR_INLET_HEAD
    ) -> tuple[list[float], dict[str, float]]:
        """Derivatives and the outputs of the three blocks at (t, s); ``inlet_head`` is the
        per-unit head at the penstock inlet (1: the reservoir, a plant's manifold head)."""
        q, z, y = s[0], s[1], s[2]
        shaft = s[3:9]
        speed = shaft[0]
        opening = self.governor.opening_at(t, y)
        if self.characteristic is not None:  # closed vanes: the column at rest, dq = 0
            head = self.characteristic.head(q, speed, opening)
            torque = self.characteristic.torque(q, speed, opening)
            dq = penstock.flow_derivative(head, self.turbine.T_w, self.formulation, inlet_head)
        else:
            head = self.turbine.head(q, speed, opening)
            torque = turbine.turbine_torque(
                self.runner, speed, opening, head, self.offset, self.formulation, self.region
            )
            dq = self.turbine.flow_derivative(q, speed, opening, inlet_head)
        sm = self.shafting.model
        qpu, hpu = self.shafting.per_unit(q), self.shafting.per_unit(head)
        load = self.load(t)
        thdd, xdd, ydd = sm.accelerations(shaft, torque, load, qpu, hpu)
        accel, reaction = sm.acceleration_outputs(shaft, thdd, xdd, ydd)
        if self.governor.mode == "pid":
            dz, dy = self.governor.derivatives((z, y), speed, accel)
        else:
            dz, dy = 0.0, 0.0
        deriv = [dq, dz, dy, accel, sm.omega(speed), shaft[4], shaft[5], xdd, ydd]
        x2, y2, r1, r2 = sm.runner_outputs(shaft)
        out = {
            "PenstockTurbine.torque": torque,
            "PenstockTurbine.flow": q,
            "PenstockTurbine.head": head,
            "GovernorServo.opening": opening,
            "Shafting.speed": speed,
            "Shafting.angular_acceleration": accel,
            "Shafting.omega": sm.omega(speed),
            "Shafting.theta": math.fmod(shaft[1], 2 * math.pi),
            "Shafting.x1": shaft[2],
            "Shafting.y1": shaft[3],
            "Shafting.x2": x2,
            "Shafting.y2": y2,
            "Shafting.r1": r1,
            "Shafting.r2": r2,
            "Shafting.reaction_torque": reaction,
        }
        return deriv, out

    def rhs(self, t: float, s: Sequence[float]) -> list[float]:
        """d/dt of the state vector; raises ``ArithmeticError`` on a non-finite derivative
        (otherwise an adaptive solver shrinks its step without end)."""
        deriv = self.evaluate(t, s)[0]
        if not math.isfinite(sum(deriv)):
            raise ArithmeticError(f"non-finite derivative {deriv} at t = {t:.9g} s")
        return deriv

    def region_event(self, limit_index: int) -> Callable[[float, Sequence[float]], float]:
        """Event function: opening minus a region limit (y_b1 or y_b2, paper 0.6 or 0.85)."""
        limit = self.runner.region_limits[limit_index]
        return lambda t, s: self.opening(t, s) - limit

    def breakpoints(self) -> set[float]:
        """Times where the right-hand side is not smooth: load and closure-law breakpoints."""
        points = set(self.load_breakpoints)
        if self.governor.law is not None:
            points.update(self.governor.law.times)
        return points

    def region_events(self) -> list[Callable[[float, Sequence[float]], float]]:
        """The region-switch events (opening through y_b1 and y_b2); none for the
        characteristic turbine, which has no regions (its flow stops with the vanes closed)."""
        if self.characteristic is not None:
            return []
        return [self.region_event(0), self.region_event(1)]

    def standstill_events(self) -> list[Callable[[float, Sequence[float]], float]]:
        """Event function of the standstill stop: the shaft speed omega."""
        return [lambda t, s: self.shafting.model.omega(s[3])]

    @property
    def discrete_state(self) -> tuple:
        """The turbine's torque offset D and active region."""
        return self.offset, self.region

    @discrete_state.setter
    def discrete_state(self, value: tuple) -> None:
        self.offset, self.region = value

    def switch_region(self, t: float, s: Sequence[float]) -> None:
        """At a region-switch event or a restart: bring the region and offset D up to date.

        At an event the opening sits on the limit, so the new region is that of the opening a
        moment (1 ns) ahead along the solution; D changes so the torque stays continuous.
        """
        if self.characteristic is not None:
            return
        dt = 1e-9
        ds = self.rhs(t, s)
        ahead = [si + dt * di for si, di in zip(s, ds, strict=True)]
        self.switch_to(self.opening_region(t + dt, ahead), s[3])

    def restart_state(self, t: float, s: Sequence[float]) -> list[float]:
        """The state an integration segment starts from at t: ``s``, but with the
        characteristic turbine's vanes closed no flow (the column at rest)."""
        out = list(s)
        if self.characteristic is not None and is_closed(
            to_per_unit(self.opening(t, s), self.formulation)
        ):
            out[0] = rated_value(self.formulation) - 1.0  # no flow through closed vanes
        return out

    def opening_region(self, t: float, s: Sequence[float]) -> int:
        """The region of Eq. 2 of the opening at (t, s)."""
        return turbine.opening_region(self.runner, self.opening(t, s))

    def switch_to(self, new_region: int, speed: float) -> None:
        """Enter ``new_region`` at ``speed``: D changes so the torque stays continuous."""
        if new_region != self.region:
            self.offset = turbine.region_change_offset(
                self.runner, self.offset, speed, self.region, new_region, self.formulation
            )
            self.region = new_region


class MonolithicSystem(Protocol):
    """What :func:`integrate_monolithic` needs of a coupled model: one unit
    (:class:`CoupledSystem`) or a plant (:class:`~hydrocosim.fmus.physics.plant.PlantSystem`)."""

    discrete_state: tuple

    @property
    def output_names(self) -> Sequence[str]: ...

    def initial_state(self) -> list[float]: ...
    def rhs(self, t: float, s: Sequence[float]) -> list[float]: ...
    def evaluate(self, t: float, s: Sequence[float]) -> tuple[list[float], dict[str, float]]: ...
    def breakpoints(self) -> set[float]: ...
    def region_events(self) -> list[Callable[[float, Sequence[float]], float]]: ...
    def standstill_events(self) -> list[Callable[[float, Sequence[float]], float]]: ...
    def switch_region(self, t: float, s: Sequence[float]) -> None: ...
    def restart_state(self, t: float, s: Sequence[float]) -> list[float]: ...


class MonolithicSolution:
    """Dense solution of the coupled system: :meth:`outputs` at any times in [0, t_end]."""

    def __init__(
        self, system: MonolithicSystem, segments: list[tuple[float, float, Callable, tuple]]
    ):
        self.system = system
        self.segments = segments
        """(t_start, t_end, dense interpolant, discrete state) per integration segment."""
        self.t_end = segments[-1][1]

    def outputs(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """The outputs of the system's ``output_names`` and ``time`` at ``times``
        (increasing) [s]."""
        system = self.system
        names = system.output_names
        times = np.asarray(times, dtype=float)
        out = {name: np.empty(len(times)) for name in names}
        saved = system.discrete_state
        seg = 0
        for i, t in enumerate(times):
            while seg < len(self.segments) - 1 and t > self.segments[seg][1]:
                seg += 1
            _, _, dense, discrete = self.segments[seg]
            system.discrete_state = discrete
            _, values = system.evaluate(float(t), dense(t))
            for name in names:
                out[name][i] = values[name]
        system.discrete_state = saved
        out["time"] = times
        return out


def integrate_monolithic(
    system: MonolithicSystem,
    t_end: float,
    rtol: float = 1e-10,
    atol: float = 1e-13,
    max_step: float = 0.01,
    method: str = "DOP853",
    stop_at_standstill: bool = False,
    progress: Callable[[float], None] | None = None,
) -> MonolithicSolution:
    """Integrate the coupled system with scipy ``solve_ivp`` and dense output.

    The integration restarts at every load and closure-law breakpoint (discontinuities of the
    right-hand side) and at every turbine region-switch event, where D is updated. With
    ``stop_at_standstill`` it ends where the shaft speed omega (of any unit) reaches 0
    (:attr:`MonolithicSolution.t_end` is then that time). ``progress``, if given, is called
    now and then with the fraction of [0, t_end] integrated.
    """
    from scipy.integrate import solve_ivp

    rhs = system.rhs
    if progress is not None:
        calls = [0]

        def rhs(t: float, s: Any) -> Any:  # the same function, reporting every 256 calls
            calls[0] += 1
            if not calls[0] & 255:
                progress(t / t_end)
            return system.rhs(t, s)

    breaks = sorted(b for b in system.breakpoints() if 0.0 < b < t_end)
    events = system.region_events()
    standstill = range(len(events), len(events))
    if stop_at_standstill:
        stops = system.standstill_events()
        standstill = range(len(events), len(events) + len(stops))
        events += stops
    for ev in events:
        ev.terminal = True  # type: ignore[attr-defined]

    segments: list[tuple[float, float, Callable, tuple]] = []
    t0, s0 = 0.0, system.initial_state()
    edges = [*breaks, t_end]
    while t0 < t_end - 1e-12:
        t1 = next(b for b in edges if b > t0 + 1e-12)
        system.switch_region(t0, s0)
        s0 = system.restart_state(t0, s0)
        sol = solve_ivp(
            rhs,
            (t0, t1),
            s0,
            method=method,
            rtol=rtol,
            atol=atol,
            max_step=max_step,
            dense_output=True,
            events=events,
        )
        if sol.status == -1:
            raise ArithmeticError(
                f"monolithic solver failed at t = {sol.t[-1]:.6g} s: {sol.message}"
            )
        segments.append((t0, float(sol.t[-1]), sol.sol, system.discrete_state))
        t_stop = float(sol.t[-1])
        s0 = list(sol.y[:, -1])
        if sol.status == 1 and any(len(sol.t_events[i]) for i in standstill):
            break
        if sol.status == 1:  # region-switch event: new D, then step just past the event
            system.switch_region(t_stop, s0)
            t_nudge = min(t_stop + 1e-9, t1)
            if t_nudge > t_stop:
                nudge = solve_ivp(
                    system.rhs,
                    (t_stop, t_nudge),
                    s0,
                    method=method,
                    rtol=rtol,
                    atol=atol,
                    dense_output=True,
                )
                segments.append((t_stop, t_nudge, nudge.sol, system.discrete_state))
                s0 = list(nudge.y[:, -1])
                t_stop = t_nudge
        t0 = t_stop
    return MonolithicSolution(system, segments)


def solve_monolithic(
    system: MonolithicSystem, t_end: float, output_times: np.ndarray, **options: float | str
) -> dict[str, np.ndarray]:
    """:func:`integrate_monolithic`, then the outputs on ``output_times``."""
    return integrate_monolithic(system, t_end, **options).outputs(output_times)  # type: ignore[arg-type]
