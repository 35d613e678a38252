"""Francis turbine by the surface-cluster method (paper Eq. 1-3, 8, 28; docs/model.md, Turbine and
Region switches; docs/turbine.md, the method and a runner of your own).

Torque and flow of the turbine as functions of speed, guide-vane opening and head, integrated
along the path a-b-c-d of Fig. 1 from the rated point with the transfer coefficients of Eq. 2,
which describe one runner (:class:`SurfaceCluster`; the paper's in parentheses):

    e_x = e_x1 x + e_x0 (-0.16 x - 0.3),   e_h = e_h1 y (1.67 y),
    e_y = c(y) (1 - c_yx x) (c(y)(1 - 0.6 x)),
    e_qx (-0.15),  e_qy = e_qy0 + e_qy1 y (1.65 - y),  e_qh = e_qh0 + e_qh1 y (0.17 + 0.4 y),

with the piecewise opening coefficient c(y) = c_y1 (y < y_b1), c_y2 (y_b1 <= y < y_b2),
c_y3 (y >= y_b2); the paper's 1.548, 1.2, 0.385 with the limits 0.6 and 0.85.

Repairs (docs/model.md, Repairs G1, G4): the flow is q = q_s(x, y) + e_qh(y) h (Eq. 3 has the
wrong sign of the head term); the torque is the algebraic form plus an offset D that changes at a
region switch so that m_t stays continuous (the paper integrates dm_t/dt as an ODE, Eq. 8/28).

All values are relative: deviations (formulation ``deviation``) or per-unit (``per-unit``).
Every function takes the runner first; the expressions keep the operations of the paper's
constants in their order, so that the paper's runner gives the same bits as the constants did.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import astuple, dataclass, fields
from functools import cache
from typing import TYPE_CHECKING

from .errors import ModelRangeError
from .formulation import DEVIATION, PER_UNIT, Formulation

if TYPE_CHECKING:
    import pandas as pd

#: Largest |q_s(1, 1) - 1| of a per-unit runner: its rated point must be steady.
RATED_FLOW_TOLERANCE = 1e-9


class RunnerParameterError(ValueError):
    """Coefficients that make the surface-cluster turbine singular or unsteady in its range."""

    def __init__(self, parameter: str, expected: str, involved: tuple[str, ...] = ()):
        self.parameter = parameter
        """The catalogue parameter to change."""
        self.expected = expected
        """What was expected, and what was found."""
        self.involved = (parameter, *(n for n in involved if n != parameter))
        """Every parameter of the violated relation, :attr:`parameter` first."""
        super().__init__(f"{parameter}: {expected}")


@dataclass(frozen=True)
class SurfaceCluster:
    """One runner's transfer coefficients of Eq. 2 and its opening regions [-].

    The fields are the catalogue parameters of the same names (block PenstockTurbine, source
    "paper Eq. 2"); :meth:`paper` is the paper's runner. The region index 0, 1, 2 of
    :func:`opening_region` is the region of c_y1, c_y2, c_y3.
    """

    e_x1: float
    """Speed slope of e_x = e_x1 x + e_x0: d e_x/dx (paper -0.16; m_t has e_x1 x^2/2)."""
    e_x0: float
    """Torque-speed coefficient at rated speed, e_x(0) (paper -0.3)."""
    e_h1: float
    """Torque-head coefficient per unit opening, e_h = e_h1 y (paper 1.67)."""
    c_y1: float
    """Opening coefficient c of e_y = c (1 - c_yx x) for y < y_b1 (paper 1.548)."""
    c_y2: float
    """Opening coefficient c for y_b1 <= y < y_b2 (paper 1.2)."""
    c_y3: float
    """Opening coefficient c for y >= y_b2 (paper 0.385)."""
    c_yx: float
    """Speed factor of e_y = c (1 - c_yx x) (paper 0.6)."""
    y_b1: float
    """Lower region limit of the opening (paper 0.6)."""
    y_b2: float
    """Upper region limit of the opening, > y_b1 (paper 0.85)."""
    e_qx: float
    """Flow-speed coefficient e_qx (paper -0.15)."""
    e_qy0: float
    """Flow-opening coefficient at zero opening, e_qy = e_qy0 + e_qy1 y (paper 1.65)."""
    e_qy1: float
    """Opening slope of e_qy (paper -1; q_s has e_qy1 y^2/2)."""
    e_qh0: float
    """Flow-head coefficient at zero opening, e_qh = e_qh0 + e_qh1 y (paper 0.17)."""
    e_qh1: float
    """Opening slope of e_qh (paper 0.4)."""

    @classmethod
    def from_mapping(cls, values: Mapping[str, float]) -> SurfaceCluster:
        """From catalogue values by name (other names are ignored); not checked."""
        return cls(**{name: float(values[name]) for name in PARAMETER_NAMES})

    @classmethod
    def paper(cls) -> SurfaceCluster:
        """The paper's runner: the catalogue's values (set ``table1``, source paper Eq. 2)."""
        return _paper_runner()

    def as_dict(self) -> dict[str, float]:
        """The coefficients by catalogue name, in :data:`PARAMETER_NAMES` order."""
        return dict(zip(PARAMETER_NAMES, astuple(self), strict=True))

    @property
    def region_limits(self) -> tuple[float, float]:
        """The opening limits (y_b1, y_b2) between the three regions."""
        return (self.y_b1, self.y_b2)

    @property
    def region_coefficients(self) -> tuple[float, float, float]:
        """The opening coefficient c of each region, (c_y1, c_y2, c_y3)."""
        return (self.c_y1, self.c_y2, self.c_y3)

    def problem(self, formulation: Formulation | None = None) -> RunnerParameterError | None:
        """Why these coefficients make the turbine singular or unsteady, or None.

        Checked beyond each parameter's catalogue range: the region limits in order, e_qh > 0
        over the openings [0, 1] (the head equation divides by it), and for ``per-unit`` a
        steady rated point, q_s(1, 1) = e_qy0 + e_qy1/2 + e_qx = 1.
        """
        if not self.y_b1 < self.y_b2:
            return RunnerParameterError(
                "y_b2",
                f"expected a region limit above y_b1 = {self.y_b1:g} (the opening regions of "
                f"Eq. 2 in order), got {self.y_b2:g}",
                ("y_b1",),
            )
        top = self.e_qh0 + self.e_qh1
        if not top > 0.0:
            return RunnerParameterError(
                "e_qh1",
                f"expected e_qh = e_qh0 + e_qh1 y > 0 over the openings [0, 1] (Eq. 3 divides "
                f"by it), got e_qh = {top:g} at y = 1 with e_qh1 = {self.e_qh1:g}",
                ("e_qh0",),
            )
        if formulation == PER_UNIT:
            rated = flow_at_rated_head(self, 1.0, 1.0)
            if not abs(rated - 1.0) <= RATED_FLOW_TOLERANCE:
                return RunnerParameterError(
                    "e_qy0",
                    f"expected a steady per-unit rated point, e_qy0 + e_qy1/2 + e_qx = 1 (e_qy0 = "
                    f"{1.0 - 0.5 * self.e_qy1 - self.e_qx:.10g}), got {rated:.10g} with "
                    f"e_qy0 = {self.e_qy0:g}",
                    ("e_qy1", "e_qx"),
                )
        return None

    def check(self, formulation: Formulation | None = None) -> SurfaceCluster:
        """Itself, or :class:`RunnerParameterError` (:meth:`problem`)."""
        problem = self.problem(formulation)
        if problem is not None:
            raise problem
        return self


PARAMETER_NAMES: tuple[str, ...] = tuple(f.name for f in fields(SurfaceCluster))
"""The catalogue parameters of the surface-cluster turbine, in the order of the fields of
:class:`SurfaceCluster` (and of the C kernel's HcSurfaceCluster)."""


@cache
def _paper_runner() -> SurfaceCluster:
    from .parameters import parameter_values

    return SurfaceCluster.from_mapping(parameter_values("table1"))


def opening_region(runner: SurfaceCluster, opening: float) -> int:
    """Region index 0, 1, 2 of Eq. 2 for an opening y (or Y): y < y_b1, < y_b2, >= y_b2.

    Region 0 extends to negative y, since in the deviation formulation y is a deviation
    (docs/model.md, Repairs G18).
    """
    if opening < runner.y_b1:
        return 0
    if opening < runner.y_b2:
        return 1
    return 2


def opening_coefficient(runner: SurfaceCluster, opening: float) -> float:
    """Opening coefficient c(y) of e_y = c(y)(1 - c_yx x) (Eq. 2) [-]."""
    return runner.region_coefficients[opening_region(runner, opening)]


def head_flow_coefficient(runner: SurfaceCluster, opening: float) -> float:
    """Flow-head transfer coefficient e_qh = e_qh0 + e_qh1 y (Eq. 2) [-]."""
    return runner.e_qh0 + runner.e_qh1 * opening


def flow_at_rated_head(runner: SurfaceCluster, speed: float, opening: float) -> float:
    """Flow at rated head q_s = e_qy0 y + e_qy1 y^2/2 + e_qx x (Eq. 3 with h = 0) [pu].

    The same polynomial serves both formulations: in ``per-unit``, q_s(1, 1) = 1 for a runner
    whose rated point is steady (:meth:`SurfaceCluster.problem`).
    """
    return runner.e_qy0 * opening + 0.5 * runner.e_qy1 * opening * opening + runner.e_qx * speed


def turbine_head(
    runner: SurfaceCluster, flow: float, speed: float, opening: float, formulation: Formulation
) -> float:
    """Relative head from flow, speed and opening: h = (q - q_s)/e_qh (repaired Eq. 3) [pu].

    Returns the deviation h (``deviation``) or H = 1 + (Q - q_s)/e_qh (``per-unit``, Eq. 28).
    Raises :class:`ModelRangeError` where e_qh <= 0 (for the paper's runner opening <= -0.425:
    reachable only in the deviation formulation, at a large load rejection), where the head
    equation is singular.
    """
    a = head_flow_coefficient(runner, opening)
    if a <= 0.0:
        raise ModelRangeError(
            f"flow-head coefficient e_qh = {runner.e_qh0:g} + {runner.e_qh1:g} y = {a:.4g} <= 0 "
            f"at opening y = {opening:.6g}: the head equation (Eq. 3) is singular"
        )
    h = (flow - flow_at_rated_head(runner, speed, opening)) / a
    return h if formulation == DEVIATION else 1.0 + h


def turbine_flow(
    runner: SurfaceCluster, head: float, speed: float, opening: float, formulation: Formulation
) -> float:
    """Relative flow from head, speed and opening: q = q_s + e_qh h (repaired Eq. 3) [pu].

    The inverse of :func:`turbine_head`: q (``deviation``, head h) or Q = q_s + e_qh (H - 1)
    (``per-unit``, head H). Linear in the head, which gives the elastic penstock's turbine node
    a closed form (:func:`hydrocosim.fmus.physics.moc.turbine_boundary`).
    """
    h = head if formulation == DEVIATION else head - 1.0
    return flow_at_rated_head(runner, speed, opening) + head_flow_coefficient(runner, opening) * h


def opening_term_factor(
    runner: SurfaceCluster, speed: float, opening: float, formulation: Formulation
) -> float:
    """The factor g that multiplies c(y) in the torque: (1 - c_yx x) y, or (1 - c_yx X)(Y - 1).

    In ``per-unit`` only the opening is re-based to Y - 1 (docs/model.md, Repairs G5: Eq. 28 as
    printed).
    """
    if formulation == DEVIATION:
        return (1.0 - runner.c_yx * speed) * opening
    return (1.0 - runner.c_yx * speed) * (opening - 1.0)


def turbine_torque(
    runner: SurfaceCluster,
    speed: float,
    opening: float,
    head: float,
    offset: float,
    formulation: Formulation,
    region: int | None = None,
) -> float:
    """Turbine torque m_t (deviation) or M (per-unit) from the surface cluster (Eq. 3, 28) [pu].

    ``deviation``: m_t = e_x1 x^2/2 + e_x0 x + e_h1 y h + c(y)(1 - c_yx x) y + D.
    ``per-unit``:  M = 1 + e_x1 (X^2-1)/2 + e_x0 (X-1) + e_h1 (Y H - 1) + c(Y)(1 - c_yx X)(Y-1)
    + D. ``offset`` is D, the region-switch offset that keeps the torque continuous
    (:func:`region_switch_offset`). ``region`` fixes the region of c(y) (an integrator between
    two switch events keeps the region it started in); by default it follows the opening.
    """
    c = (
        opening_coefficient(runner, opening)
        if region is None
        else runner.region_coefficients[region]
    )
    g = opening_term_factor(runner, speed, opening, formulation)
    half = 0.5 * runner.e_x1  # the paper's -0.08 (exact: halving is)
    if formulation == DEVIATION:
        return (
            half * speed * speed
            + runner.e_x0 * speed
            + runner.e_h1 * opening * head
            + c * g
            + offset
        )
    return (
        1.0
        + half * (speed * speed - 1.0)
        + runner.e_x0 * (speed - 1.0)
        + runner.e_h1 * (opening * head - 1.0)
        + c * g
        + offset
    )


def region_switch_offset(
    runner: SurfaceCluster,
    offset: float,
    speed: float,
    old_opening: float,
    new_opening: float,
    formulation: Formulation,
) -> float:
    """New torque offset D after the opening moves from ``old_opening`` to ``new_opening``.

    See :func:`region_change_offset`; the regions are those of the two openings.
    """
    return region_change_offset(
        runner,
        offset,
        speed,
        opening_region(runner, old_opening),
        opening_region(runner, new_opening),
        formulation,
    )


def region_change_offset(
    runner: SurfaceCluster,
    offset: float,
    speed: float,
    old_region: int,
    new_region: int,
    formulation: Formulation,
) -> float:
    """New torque offset D after the opening passes from ``old_region`` into ``new_region``.

    For every region limit y_b crossed, D+ = D- + (c- - c+) g(x, y_b) (docs/model.md, Region
    switches), with g evaluated on the limit, so m_t is continuous in y at the switch, exactly as
    integrating the paper's dm_t/dt (Eq. 8/28) would give. Several limits crossed at once are
    taken in order.
    """
    limits, coefficients = runner.region_limits, runner.region_coefficients
    step = 1 if new_region > old_region else -1
    region = old_region
    while region != new_region:
        nxt = region + step
        limit = limits[min(region, nxt)]
        g = opening_term_factor(runner, speed, limit, formulation)
        offset += (coefficients[region] - coefficients[nxt]) * g
        region = nxt
    return offset


def steady_characteristic(
    runner: SurfaceCluster, speed: float, opening: float, head: float
) -> tuple[float, float]:
    """Per-unit flow Q and torque M of the runner at speed X, opening Y and head H [pu]: Eq. 3
    in its per-unit form (Eq. 28) integrated along a-b-c-d from the rated point (Eq. 1).

    The path crosses the region limits between Y = 1 and Y at the speed X (b-c is a line of
    constant speed), so the offset D is that of those crossings at X and M is continuous in Y.
    This is the runner's characteristic surface that :func:`characteristic_table` tabulates
    and the fit of :mod:`hydrocosim.unit.turbine_fit` inverts.
    """
    offset = region_change_offset(
        runner, 0.0, speed, opening_region(runner, 1.0), opening_region(runner, opening), PER_UNIT
    )
    flow = turbine_flow(runner, head, speed, opening, PER_UNIT)
    return flow, turbine_torque(runner, speed, opening, head, offset, PER_UNIT)


def characteristic_table(
    runner: SurfaceCluster,
    openings: Sequence[float],
    speeds: Sequence[float],
    heads: Sequence[float] = (1.0,),
) -> pd.DataFrame:
    """The runner's first-quadrant characteristic on a grid, per-unit of the rated point.

    Columns ``opening, speed, head, flow, torque`` (the per-unit input of ``hydrocosim turbine
    fit``), rows in the order opening, speed, head (the opening column non-decreasing when
    ``openings`` is), values of :func:`steady_characteristic`.

    Parameters
    ----------
    runner : the coefficients of Eq. 2
    openings : guide-vane openings Y [pu], e.g. ``numpy.linspace(0.05, 1, 20)``
    speeds : speeds X [pu]
    heads : heads H [pu]
    """
    import pandas as pd

    rows = []
    for y in openings:
        for x in speeds:
            for h in heads:
                q, m = steady_characteristic(runner, float(x), float(y), float(h))
                rows.append((float(y), float(x), float(h), q, m))
    return pd.DataFrame(rows, columns=["opening", "speed", "head", "flow", "torque"])
