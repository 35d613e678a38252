"""Mock simulators for the orchestrator tests: blocks made of small Python functions with the
same adapter interface as the FMUs (libcosim style), no FMU needed."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path

from hydrocosim.cosim.model import ModelInfo, VariableInfo
from hydrocosim.cosim.simulators import ParameterValue, Simulator
from hydrocosim.errors import FMUError
from hydrocosim.fmus.interface import FEEDTHROUGH, FORMULATION, GOVERNOR_MODE
from hydrocosim.fmus.physics.parameters import catalogue
from hydrocosim.fmus.tables import LAW_POINTS, array_parameters, closure_law_of

State = list[float]
Inputs = Mapping[str, float]
Params = Mapping[str, ParameterValue]
OutputsFn = Callable[[float, State, Inputs, Params], dict[str, float]]
StepFn = Callable[[float, float, State, Inputs, Params], State]


def make_model(
    name: str,
    inputs: Mapping[str, str],
    outputs: Mapping[str, str],
    parameters: Mapping[str, ParameterValue],
    feedthrough: Mapping[str, tuple[str, ...]] | None = None,
) -> ModelInfo:
    """A model description with real inputs/outputs (name → unit), typed parameters and the
    outputs' declared direct dependencies (output → inputs; ``None``: none declared, each
    output then depends on every input)."""
    variables: dict[str, VariableInfo] = {}
    vr = 0
    for pname, value in parameters.items():
        kind = (
            "Boolean"
            if isinstance(value, bool)
            else "String"
            if isinstance(value, str)
            else "Integer"
            if isinstance(value, int)
            else "Real"
        )
        variables[pname] = VariableInfo(pname, vr, "parameter", kind, None, "fixed", str(value))
        vr += 1
    for causality, spec in (("input", inputs), ("output", outputs)):
        for vname, unit in spec.items():
            variables[vname] = VariableInfo(vname, vr, causality, "Real", unit)
            vr += 1
    return ModelInfo(
        model_name=name,
        fmi_version="2.0",
        variables=variables,
        model_identifier=name,
        guid=f"mock-{name}",
        dependencies=dict(feedthrough or {}),
    )


class MockSimulator(Simulator):
    """A block defined by ``outputs_fn(t, state, u, p)`` and ``step_fn(t, dt, state, u, p)``.

    ``fail_at`` makes ``do_step`` fail (``fail_kind`` "discard", "error" or "interrupt") at the
    first communication point >= fail_at. Every call is appended to ``calls``. ``feedthrough``
    declares the outputs' direct dependencies (output → inputs) in the model description.
    """

    def __init__(
        self,
        name: str,
        inputs: Mapping[str, str],
        outputs: Mapping[str, str],
        parameters: Mapping[str, ParameterValue],
        initial: Callable[[Params], State],
        outputs_fn: OutputsFn,
        step_fn: StepFn,
        fail_at: float | None = None,
        fail_kind: str = "discard",
        feedthrough: Mapping[str, tuple[str, ...]] | None = None,
    ) -> None:
        super().__init__(name, make_model(name, inputs, outputs, parameters, feedthrough))
        self.defaults = dict(parameters)
        self.initial, self.outputs_fn, self.step_fn = initial, outputs_fn, step_fn
        self.fail_at, self.fail_kind = fail_at, fail_kind
        self.params: dict[str, ParameterValue] = {}
        self.state: State = []
        self.u: dict[str, float] = {n: 0.0 for n in inputs}
        self.time = 0.0
        self.calls: list[tuple[str, float]] = []
        self.step_inputs: list[tuple[float, dict[str, float]]] = []
        self.closed = False
        self.state_support = True
        """Whether the mock saves and restores its state (an FMU's canGetAndSetFMUstate)."""

    def setup(
        self, start_time: float, stop_time: float, parameters: Mapping[str, ParameterValue]
    ) -> None:
        self.params = {**self.defaults, **parameters}
        self.state = list(self.initial(self.params))
        self.time = start_time
        self.calls.append(("setup", start_time))

    def exit_initialization(self) -> None:
        self.calls.append(("exit_initialization", self.time))

    def write_inputs(self) -> None:
        for name, value in zip(self.input_names, self.inputs, strict=True):
            self.u[name] = float(value)
        self.calls.append(("write_inputs", self.time))

    def read_outputs(self) -> None:
        values = self.outputs_fn(self.time, self.state, self.u, self.params)
        for i, name in enumerate(self.output_names):
            self.outputs[i] = values[name]
        self.calls.append(("read_outputs", self.time))

    def do_step(self, time: float, step: float) -> None:
        self.calls.append(("do_step", time))
        self.step_inputs.append((time, dict(self.u)))
        if self.fail_at is not None and time >= self.fail_at - 1e-12:
            if self.fail_kind == "interrupt":
                raise KeyboardInterrupt
            raise FMUError(
                self.name, time, "fmi2DoStep returned discard (mock)", status=self.fail_kind
            )
        self.state = list(self.step_fn(time, step, self.state, self.u, self.params))
        self.time = time + step

    def close(self) -> None:
        self.closed = True

    @property
    def can_save_state(self) -> bool:
        return self.state_support

    def save_state(self) -> None:
        self.calls.append(("save_state", self.time))
        self._saved = (list(self.state), self.time, dict(self.u))

    def restore_state(self) -> None:
        self.calls.append(("restore_state", self.time))
        state, self.time, u = self._saved
        self.state, self.u = list(state), dict(u)


# -- a two-block linear oscillator with an exact solution (x' = y, y' = -x) ----------------
def oscillator(extra_outputs: bool = False) -> dict[str, MockSimulator]:
    """Blocks A (state x, input y) and B (state y, input x); x = cos t, y = -sin t.

    Each block integrates its own state exactly for a held input, so the only error is the
    coupling error. B also outputs ``speed`` = y with derivative ``angular_acceleration`` = -x
    (direct feedthrough of its input) when ``extra_outputs``.
    """
    a = MockSimulator(
        "A",
        {"y": "1"},
        {"x": "1"},
        {},
        lambda p: [1.0],
        lambda t, s, u, p: {"x": s[0]},
        lambda t, dt, s, u, p: [s[0] + dt * u["y"]],
        feedthrough={"x": ()},
    )
    outs = {"y": "1"} | ({"speed": "1", "angular_acceleration": "1/s"} if extra_outputs else {})
    b = MockSimulator(
        "B",
        {"x": "1"},
        outs,
        {},
        lambda p: [0.0],
        lambda t, s, u, p: {"y": s[0], "speed": s[0], "angular_acceleration": -u["x"]},
        lambda t, dt, s, u, p: [s[0] - dt * u["x"]],
        feedthrough={"y": (), "speed": (), "angular_acceleration": ("x",)},
    )
    return {"A": a, "B": b}


# -- a mock hydropower unit with the real blocks' names, variables and units -------------
def _catalogue_params(block: str) -> dict[str, ParameterValue]:
    out: dict[str, ParameterValue] = {
        p.name: p.value for p in catalogue().values() if p.block == block
    }
    out.update(formulation=FORMULATION.value("deviation"), substep=0.005)
    return out


def _rated(p: Params) -> float:
    return 1.0 if p.get("formulation") == FORMULATION.value("per-unit") else 0.0


def penstock_turbine(**kw) -> MockSimulator:
    """q' = (y - 0.15 x - q)/T_w about the rated point; h = -(T_w q'); m = q + 0.5 h - 0.3 x."""

    def drive(s: State, u: Inputs, p: Params) -> float:
        r = _rated(p)
        return (u["opening"] - r) - 0.15 * (u["speed"] - r) - (s[0] - r)

    def outputs(t: float, s: State, u: Inputs, p: Params) -> dict[str, float]:
        r = _rated(p)
        h = -drive(s, u, p)
        return {
            "torque": r + (s[0] - r) + 0.5 * h - 0.3 * (u["speed"] - r),
            "flow": s[0],
            "head": r + h,
        }

    def step(t: float, dt: float, s: State, u: Inputs, p: Params) -> State:
        g = drive(s, u, p)
        return [s[0] + g * (1.0 - math.exp(-dt / float(p["T_w"])))]

    return MockSimulator(
        "PenstockTurbine",
        {"speed": "pu", "opening": "pu"},
        {"torque": "pu", "flow": "pu", "head": "pu"},
        _catalogue_params("PenstockTurbine"),
        lambda p: [_rated(p)],
        outputs,
        step,
        feedthrough=FEEDTHROUGH["PenstockTurbine"],
        **kw,
    )


def governor_servo(**kw) -> MockSimulator:
    """PID + servo (explicit Euler substeps), or the closure law in ``law`` mode."""
    params = _catalogue_params("GovernorServo") | {"mode": 1, "closure_law_points": 2}
    params |= array_parameters("closure_law_time", [0.0, 20.0] + [0.0] * (LAW_POINTS - 2))
    params |= array_parameters("closure_law_opening", [1.0] + [0.0] * (LAW_POINTS - 1))

    def opening(t: float, s: State, p: Params) -> float:
        if p["mode"] == GOVERNOR_MODE.value("law"):
            n = int(p["closure_law_points"])
            times = [float(p[f"closure_law_time[{i}]"]) for i in range(1, n + 1)]
            openings = [float(p[f"closure_law_opening[{i}]"]) for i in range(1, n + 1)]
            return closure_law_of(n, times, openings).opening(t)
        return _rated(p) + s[1]

    def step(t: float, dt: float, s: State, u: Inputs, p: Params) -> State:
        z, y = s
        n = max(1, math.ceil(dt / 0.002))
        h = dt / n
        x = u["speed"] - _rated(p)
        for _ in range(n):
            v = (
                -float(p["k_p"]) * x
                - float(p["k_i"]) * z
                - float(p["k_d"]) * u["angular_acceleration"]
            )
            z, y = z + h * x, y + h * (v - y) / float(p["T_y"])
        return [z, y]

    return MockSimulator(
        "GovernorServo",
        {"speed": "pu", "angular_acceleration": "1/s"},
        {"opening": "pu"},
        params,
        lambda p: [0.0, 0.0],
        lambda t, s, u, p: {"opening": opening(t, s, p)},
        step,
        feedthrough={"opening": ()},
        **kw,
    )


def shafting(**kw) -> MockSimulator:
    """T_ab x' = m - m_g; theta' = omega_r (1 + x); a circular 0.2 mm orbit."""

    def acc(u: Inputs, p: Params) -> float:
        return (u["torque"] - u["load_torque"]) / float(p["T_ab"])

    def outputs(t: float, s: State, u: Inputs, p: Params) -> dict[str, float]:
        x, th = s
        w = float(p["omega_r"]) * (1.0 + x - _rated(p))
        c, sn = 2e-4 * math.cos(th), 2e-4 * math.sin(th)
        return {
            "speed": x,
            "angular_acceleration": acc(u, p),
            "omega": w,
            "theta": th,
            "x1": c,
            "y1": sn,
            "x2": c + 1e-6,
            "y2": sn,
            "r1": 2e-4,
            "r2": 2e-4,
            "reaction_torque": 0.0,
        }

    def step(t: float, dt: float, s: State, u: Inputs, p: Params) -> State:
        x, th = s
        a = acc(u, p)
        w_mean = float(p["omega_r"]) * (1.0 + x - _rated(p) + 0.5 * a * dt)
        return [x + a * dt, th + w_mean * dt]

    params = _catalogue_params("Shafting") | {"start_on_rated_orbit": True}
    return MockSimulator(
        "Shafting",
        {"torque": "pu", "load_torque": "pu", "flow": "pu", "head": "pu"},
        {
            "speed": "pu",
            "angular_acceleration": "1/s",
            "omega": "rad/s",
            "theta": "rad",
            "x1": "m",
            "y1": "m",
            "x2": "m",
            "y2": "m",
            "r1": "m",
            "r2": "m",
            "reaction_torque": "pu",
        },
        params,
        lambda p: [_rated(p), 0.0],
        outputs,
        step,
        feedthrough=FEEDTHROUGH["Shafting"],
        **kw,
    )


MOCK_BLOCKS = {
    "PenstockTurbine": penstock_turbine,
    "GovernorServo": governor_servo,
    "Shafting": shafting,
}


def unit_mocks(**fail: dict) -> dict[str, MockSimulator]:
    """The three mock blocks; ``fail={"Shafting": {"fail_at": 0.5}}`` injects a failure."""
    return {name: make(**fail.get(name, {})) for name, make in MOCK_BLOCKS.items()}


def mock_factory(
    fail: Mapping[str, dict] | None = None, made: dict[str, MockSimulator] | None = None
) -> Callable[[str, Path], MockSimulator]:
    """A :data:`hydrocosim.unit.runner.SimulatorFactory` making mock blocks (path ignored)."""

    def factory(name: str, path: Path) -> MockSimulator:
        sim = MOCK_BLOCKS[name](**(fail or {}).get(name, {}))
        if made is not None:
            made[name] = sim
        return sim

    return factory


MOCK_PATHS = {name: Path(f"/nonexistent/{name}.fmu") for name in MOCK_BLOCKS}
"""Placeholder FMU paths for runs with :func:`mock_factory`."""
