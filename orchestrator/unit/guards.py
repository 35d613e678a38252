"""Guards before a run: what it would cost, and whether its communication step is stable.

* **Cost.** A run's computing is dominated by three counts that the parameters set: the RK4
  substeps of the turbine and the shaft (``end_time/step * ceil(step/substep)``), the MOC's
  node updates of the elastic penstock (``end_time/dt * N_p`` with ``dt = L_p/(N_p a_p)``), and
  the shooting of the rated shaft orbit before t = 0 (about six revolutions of
  ``2 pi/omega_r / 1e-3`` substeps). :func:`estimated_cost` prices them at :data:`RATES`, the
  fast end of what was measured (an idle machine, a lower bound), and :func:`check_run`
  refuses a run estimated beyond :data:`COST_BOUND_S` unless forced.
* **Stability.** The coupling holds each exchanged signal over a step. The step must resolve
  the fastest time constants the exchanged signals carry (:func:`largest_safe_step`): with
  the PID governor the servo (T_y) whose response reaches the turbine as the opening with the
  derivative kick of the acceleration (k_d > 0), and the water column (T_w) whose flow and
  torque reach the shaft; in every mode the shaft's rotation period (2 pi/omega_r), over which
  the hydraulic forces on the rotor turn. Measured (native FMUs, load decrease of 5 %,
  table1): stable up to 0.05 s = 2.5 T_y, NaN from 0.08 s; with k_d = 0 up to 0.4 s = T_w/2.
  A longer step is refused unless forced, with the largest safe step that divides the run.
  Adaptive steps (``step = "adaptive"``) are not checked: their error control shortens a
  step the coupling does not resolve; their cost is priced at ``max_step``.

Both are :class:`~hydrocosim.errors.ScenarioError` (exit 2) before any FMU starts, on the
field that decides (``parameters.substep``, ``parameters.N_p``, ``parameters.omega_r``,
``coupling.step``); ``--force`` (``force=True``) runs anyway.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from hydrocosim.fmus.interface import DEFAULT_SUBSTEP
from hydrocosim.fmus.physics.parameters import number_text

from ..errors import ScenarioError

COST_BOUND_S = 600.0
"""Largest estimated computing of a run [s] (10 min, a lower bound on an idle machine) that
runs without ``--force``."""

RATES: dict[str, dict[str, float]] = {
    "native": {"substep": 2e-6, "node": 2e-9, "orbit": 2e-6},
    "pythonfmu": {"substep": 3e-5, "node": 2e-8, "orbit": 3e-5},
}
"""Seconds per shaft (and turbine) RK4 substep, per MOC node update and per orbit substep, by
kind of FMU: the fast end of what was measured (a lower bound: a busy machine takes 2-5 times
longer)."""

ORBIT_SUBSTEP = 1e-3
"""Substep of the orbit shooting [s] (``blocks.ORBIT_SUBSTEP``)."""
ORBIT_REVOLUTIONS = 6
"""Revolutions the orbit shooting integrates at least (a Newton step with its four-column
Jacobian, and the check of convergence)."""
SERVO_STEPS = 2.5
"""The step's limit in servo time constants T_y with the PID governor's derivative kick."""


@dataclass(frozen=True)
class Cost:
    """A run's estimated computing [s] by term, and what decides each."""

    terms: dict[str, tuple[float, str, str]]
    """Term name -> (seconds, the field that sets it, what it counts)."""

    @property
    def total(self) -> float:
        """Every term [s]."""
        return sum(s for s, _, _ in self.terms.values())

    def largest(self) -> tuple[str, tuple[float, str, str]]:
        """The dominant term."""
        return max(self.terms.items(), key=lambda kv: kv[1][0])


def _kind(scenario: Any, block: str) -> str:
    kind = scenario.fmus.kind_of(block)
    return kind if kind in RATES else "native"  # a file of another tool: the fast end


def estimated_cost(scenario: Any) -> Cost:
    """The run's computing [s] by term (see the module docstring)."""
    c = scenario.coupling
    # adaptive steps: their longest step, so the cost stays a lower bound
    end, step = scenario.scenario.end_time, c.max_step if c.is_adaptive else c.fixed_step
    params = scenario.parameters
    values = scenario.model_values()
    substep = float(params.get("substep", DEFAULT_SUBSTEP))
    n_steps = end / step
    per_step = max(1, math.ceil(step / substep - 1e-9))
    shaft = _kind(scenario, "Shafting")
    terms: dict[str, tuple[float, str, str]] = {
        "substeps": (
            n_steps * per_step * RATES[shaft]["substep"],
            "parameters.substep" if "substep" in params else "coupling.step",
            f"{n_steps * per_step:.3g} RK4 substeps (substep {number_text(substep)} s in steps "
            f"of {number_text(step)} s)",
        )
    }
    if scenario.fmus.waterway == "elastic":
        n_p = values["N_p"]
        moc_step = float(params.get("moc_step", 0.0)) or values["L_p"] / (n_p * values["a_p"])
        nodes = end / moc_step * n_p
        field = next((f"parameters.{n}" for n in ("N_p", "L_p", "a_p") if n in params), "")
        terms["MOC"] = (
            nodes * RATES[_kind(scenario, "PenstockTurbine")]["node"],
            field or "parameters.N_p",
            f"{nodes:.3g} MOC node updates (N_p = {n_p:g} reaches of {moc_step:.3g} s)",
        )
    if params.get("start_on_rated_orbit", True) is not False:
        period = 2.0 * math.pi / values["omega_r"]
        n = ORBIT_REVOLUTIONS * math.ceil(period / ORBIT_SUBSTEP)
        terms["orbit"] = (
            n * RATES[shaft]["orbit"],
            "parameters.omega_r",
            f"{n:.3g} substeps of orbit shooting before t = 0 (a revolution of {period:.4g} s)",
        )
    return Cost(terms)


def largest_safe_step(scenario: Any) -> tuple[float, str]:
    """The longest communication step [s] the coupling resolves, and the time constant that
    sets it (see the module docstring)."""
    values = scenario.model_values()
    limits = [(2.0 * math.pi / values["omega_r"], "the shaft's rotation period 2 pi/omega_r")]
    if scenario.governor.mode == "pid":
        limits.append((values["T_w"] / 2.0, "half the water starting time T_w"))
        if values["k_d"] > 0.0:
            limits.append(
                (SERVO_STEPS * values["T_y"], f"{SERVO_STEPS:g} servo time constants T_y")
            )
    return min(limits)


def divisor_step(end: float, most: float) -> float:
    """The longest step of 1, 2, 2.5 or 5 times a power of ten, no longer than ``most``, that
    divides ``end`` into whole steps (``most`` itself if none does)."""
    exponent = math.floor(math.log10(most)) if most > 0 else 0
    for e in range(exponent, exponent - 7, -1):
        for m in (5.0, 2.5, 2.0, 1.0):
            h = m * 10.0**e
            n = round(end / h)
            if h <= most * (1 + 1e-12) and n >= 1 and math.isclose(n * h, end, rel_tol=1e-9):
                return float(f"{h:.12g}")
    return most


def check_run(scenario: Any, name: str, force: bool = False) -> None:
    """Refuse (:class:`ScenarioError` on the deciding field, exit 2) a run estimated beyond
    :data:`COST_BOUND_S` or with a step longer than :func:`largest_safe_step`, unless
    ``force``."""
    if force:
        return
    safe, why = largest_safe_step(scenario)
    # adaptive steps: the error control shortens a step the coupling does not resolve
    step = math.nan if scenario.coupling.is_adaptive else scenario.coupling.fixed_step
    if step > safe * (1 + 1e-9):
        suggestion = divisor_step(scenario.scenario.end_time, safe)
        raise ScenarioError(
            name,
            "coupling.step",
            f"expected a communication step of at most {safe:.3g} s ({why}: the "
            f"coupling does not resolve a longer one, the run would be unstable or wrong), got "
            f"{number_text(step)} s; use --step {number_text(suggestion)}, or --force",
        )
    cost = estimated_cost(scenario)
    if cost.total > COST_BOUND_S:
        _, (seconds, field, what) = cost.largest()
        raise ScenarioError(
            name,
            field,
            f"expected a run of at most {_duration(COST_BOUND_S)} of computing, this one needs "
            f"at least {_duration(cost.total)} ({what}: {_duration(seconds)}); use --force to "
            "run it anyway",
        )


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"
