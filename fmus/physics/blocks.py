"""The three co-simulation blocks as plain models: state, derivatives, outputs (docs/model.md,
Blocks).

Each block integrates its own states over a communication step with the inputs held, by RK4 with
equal substeps. The FMU shells (``fmus/slaves``) are thin wrappers over these classes; the
monolithic reference solver assembles the same derivative functions into one ODE.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from . import governor as gov
from . import penstock, turbine
from .formulation import DEVIATION, Formulation, check_formulation, rated_value, speed_deviation
from .initial_state import rated_shaft_state
from .integrators import rk4_integrate
from .shafting import ShaftingModel, ShaftingParameters


class TorqueRegionState:
    """The turbine's discrete state: the torque offset D and the opening region (docs/model.md,
    Region switches).

    Shared by the rigid (:class:`PenstockTurbineModel`) and the elastic
    (:class:`~hydrocosim.fmus.physics.elastic.ElasticPenstockTurbineModel`) penstock-turbine
    blocks, which differ only in the waterway.
    """

    def __init__(self, runner: turbine.SurfaceCluster, formulation: Formulation):
        self.formulation = check_formulation(formulation)
        self.runner = runner.check(self.formulation)
        """The runner's coefficients of Eq. 2, checked (:meth:`.turbine.SurfaceCluster.problem`)."""
        rated = rated_value(self.formulation)
        self.offset = 0.0
        self.region_opening = rated
        """Opening at which the offset D was last brought up to date."""
        self.region_speed = rated
        """Speed at that moment (to interpolate the speed at a crossing)."""

    def update_region(self, speed: float, opening: float) -> None:
        """State event: if the opening entered another region of Eq. 2, shift D so that the
        torque stays continuous (docs/model.md, Region switches).

        The inputs change only at communication points, so the crossing lies between the last
        inputs and these: the speed at each limit crossed is interpolated linearly between the
        two, which keeps the offset, and hence the torque, second-order accurate in the step.
        """
        old_opening, old_speed = self.region_opening, self.region_speed
        runner = self.runner
        region = turbine.opening_region(runner, old_opening)
        new_region = turbine.opening_region(runner, opening)
        while region != new_region:
            nxt = region + (1 if new_region > region else -1)
            limit = runner.region_limits[min(region, nxt)]
            frac = (limit - old_opening) / (opening - old_opening)
            speed_at_limit = old_speed + frac * (speed - old_speed)
            self.offset = turbine.region_change_offset(
                runner, self.offset, speed_at_limit, region, nxt, self.formulation
            )
            region = nxt
        self.region_opening, self.region_speed = opening, speed


class PenstockTurbineModel(TorqueRegionState):
    """Block A: rigid penstock and surface-cluster turbine.

    State: flow q (or Q). Discrete state: the torque offset D and the active opening region.
    Inputs: speed x (X), opening y (Y). Outputs: torque, flow, head (direct feedthrough).
    Parameters: T_w [s] and the runner's coefficients of Eq. 2.
    """

    def __init__(
        self, T_w: float, runner: turbine.SurfaceCluster, formulation: Formulation = DEVIATION
    ):
        if not T_w > 0.0:
            raise ValueError(f"T_w must be > 0 s, got {T_w}")
        super().__init__(runner, formulation)
        self.T_w = T_w
        self.flow = rated_value(self.formulation)

    def head(self, flow: float, speed: float, opening: float) -> float:
        """Relative head h (H) from the repaired Eq. 3."""
        return turbine.turbine_head(self.runner, flow, speed, opening, self.formulation)

    def flow_derivative(self, flow: float, speed: float, opening: float) -> float:
        """dq/dt = -h/T_w (Eq. 4/8)."""
        return penstock.flow_derivative(self.head(flow, speed, opening), self.T_w, self.formulation)

    def outputs(self, speed: float, opening: float) -> tuple[float, float, float]:
        """(torque, flow, head) at the current state for the given inputs."""
        self.update_region(speed, opening)
        h = self.head(self.flow, speed, opening)
        m = turbine.turbine_torque(self.runner, speed, opening, h, self.offset, self.formulation)
        return m, self.flow, h

    def step(self, speed: float, opening: float, dt: float, substep: float) -> None:
        """Advance the flow over ``dt`` with the inputs held."""
        self.update_region(speed, opening)
        [self.flow] = rk4_integrate(
            lambda _t, s: (self.flow_derivative(s[0], speed, opening),),
            0.0,
            [self.flow],
            dt,
            substep,
        )


class GovernorServoModel:
    """Block B: PID governor (integrated form) and servomotor, or a prescribed closure law.

    States (mode ``pid``): z = integral of x, y = opening deviation. Inputs: speed, angular
    acceleration dx/dt. Output: opening y (deviation) or Y = 1 + y (per-unit). In mode ``law``
    the opening is the closure law Y(t) (Y(t) - 1 in the deviation formulation) and the inputs
    are unused (Eq. 28 has no governor).
    """

    MODES = ("pid", "law")

    def __init__(
        self,
        k_p: float,
        k_i: float,
        k_d: float,
        T_y: float,
        formulation: Formulation = DEVIATION,
        mode: str = "pid",
        closure_law: gov.ClosureLaw | None = None,
    ):
        if mode not in self.MODES:
            raise ValueError(f"unknown governor mode {mode!r}; expected 'pid' or 'law'")
        if not T_y > 0.0:
            raise ValueError(f"T_y must be > 0 s, got {T_y}")
        if mode == "law" and closure_law is None:
            raise ValueError("governor mode 'law' needs a closure law")
        self.k_p, self.k_i, self.k_d, self.T_y = k_p, k_i, k_d, T_y
        self.formulation = check_formulation(formulation)
        self.mode = mode
        self.law = closure_law
        self.state = [0.0, 0.0]  # z, y (deviation)
        self.time = 0.0

    def derivatives(
        self, state: Sequence[float], speed: float, acceleration: float
    ) -> tuple[float, float]:
        """(dz/dt, dy/dt) of the PID integral and the servo (Eq. 6-7)."""
        return gov.governor_derivatives(
            state[0],
            state[1],
            speed_deviation(speed, self.formulation),
            acceleration,
            self.k_p,
            self.k_i,
            self.k_d,
            self.T_y,
        )

    def opening_at(self, t: float, y_deviation: float) -> float:
        """Opening output at time t for the servo state y."""
        if self.mode == "law":
            assert self.law is not None
            y = self.law.opening(t)
            return y - 1.0 if self.formulation == DEVIATION else y
        return y_deviation if self.formulation == DEVIATION else 1.0 + y_deviation

    def opening(self) -> float:
        """Opening output y (Y) at the current time and state."""
        return self.opening_at(self.time, self.state[1])

    def opening_rate(self, speed: float, acceleration: float) -> float:
        """d(opening)/dt [1/s] now: (u - y)/T_y, or the closure law's slope. It depends on the
        inputs (the derivative kick), so a master can extrapolate the opening with it."""
        if self.mode == "law":
            assert self.law is not None
            return self.law.slope(self.time)
        return self.derivatives(self.state, speed, acceleration)[1]

    def step(
        self,
        speed: float,
        acceleration: float,
        dt: float,
        substep: float,
        t_end: float | None = None,
    ) -> None:
        """Advance over ``dt`` with inputs held; ``t_end`` sets the time exactly (grid).

        The governor and servo are linear under held inputs, so the step is the exact solution
        (:func:`~hydrocosim.fmus.physics.governor.governor_exact_step`); ``substep`` is not needed.
        """
        if self.mode == "pid":
            z, y = gov.governor_exact_step(
                self.state[0],
                self.state[1],
                speed_deviation(speed, self.formulation),
                acceleration,
                self.k_p,
                self.k_i,
                self.k_d,
                self.T_y,
                dt,
            )
            self.state = [z, y]
        self.time = self.time + dt if t_end is None else t_end


#: RK4 step of the rated-orbit shooting [s]: fixed, so the initial state does not depend on the
#: integration substep and is the same in every FMU and in the monolithic reference.
ORBIT_SUBSTEP = 1e-3


class ShaftingBlock:
    """Block C: rotor dynamics and speed equation (wraps :class:`ShaftingModel`).

    State: (speed, theta, x1, y1, dx1/dt, dy1/dt), starting on the rated orbit.
    Inputs: torque, load torque, flow, head. Outputs: speed, angular acceleration, omega, rotor
    and runner displacements, reaction torque.
    """

    def __init__(
        self,
        values: Mapping[str, float],
        formulation: Formulation = DEVIATION,
        start_on_rated_orbit: bool = True,
    ):
        self.model = ShaftingModel(ShaftingParameters.from_mapping(values), formulation)
        if start_on_rated_orbit:
            self.state = rated_shaft_state(self.model.params, self.model.formulation, ORBIT_SUBSTEP)
        else:
            self.state = [rated_value(self.model.formulation), 0.0, 0.0, 0.0, 0.0, 0.0]

    @staticmethod
    def start_failure(values: Mapping[str, float], formulation: Formulation, exc: Exception) -> str:
        """Why the rated orbit to start on could not be found, naming the parameter."""
        c_s = float(values["c_s"])
        try:  # the same orbit with the seal clearance out of the way
            free = ShaftingBlock({**values, "c_s": max(1.0, 1e3 * c_s)}, formulation, True)
            radius = math.hypot(free.state[2], free.state[3])
        except ArithmeticError:
            radius = None
        if radius is not None and radius >= 0.5 * c_s:
            return (
                f"cannot start on the rated orbit: the seal clearance parameter c_s = "
                f"{c_s:g} m is too small for the rated orbit of radius r1 = {radius:.4g} m; "
                f"raise c_s or set start_on_rated_orbit = false ({exc})"
            )
        return (
            f"cannot start on the rated orbit: {exc}; check the parameters delta0 (air "
            f"gap), c_s (seal clearance) and the forcing, or set start_on_rated_orbit = "
            f"false"
        )

    def per_unit(self, value: float) -> float:
        """Flow or head input as per-unit of rated (1 + deviation in ``deviation``)."""
        return value + self.model.speed_offset

    def accelerations(
        self, torque: float, load_torque: float, flow: float, head: float
    ) -> tuple[float, float, float]:
        """(theta'', x1'', y1'') at the current state."""
        return self.model.accelerations(
            self.state, torque, load_torque, self.per_unit(flow), self.per_unit(head)
        )

    def step(
        self, torque: float, load_torque: float, flow: float, head: float, dt: float, substep: float
    ) -> None:
        """Advance over ``dt`` with inputs held; wraps theta into [0, 2 pi) at the end."""
        qpu, hpu = self.per_unit(flow), self.per_unit(head)
        model = self.model
        state = rk4_integrate(
            lambda _t, s: model.derivatives(s, torque, load_torque, qpu, hpu),
            0.0,
            self.state,
            dt,
            substep,
        )
        # keep theta small so that cos/sin stay exact over long runs
        state[1] = math.fmod(state[1], 2.0 * math.pi)
        self.state = state
