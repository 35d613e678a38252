"""Penstock as a rigid water column (paper Eq. 4; docs/model.md, Penstock)."""

from __future__ import annotations

from .formulation import DEVIATION, Formulation

#: Per-unit head at the penstock inlet of a unit fed by its own reservoir: the rated head.
RESERVOIR_INLET_HEAD = 1.0


def flow_derivative(
    head: float, T_w: float, formulation: Formulation, inlet_head: float = RESERVOIR_INLET_HEAD
) -> float:
    """Rate of change of turbine flow of the rigid water column [1/s]:
    T_w dq/dt = h_in - h (Eq. 4 with the inlet head h_in; h_in = 0 from a reservoir).

    Parameters
    ----------
    head : relative head h (``deviation``) or per-unit head H (``per-unit``) at the turbine [pu]
    T_w : flow inertia time constant [s]
    inlet_head : per-unit head H_in/H_r at the penstock inlet in either formulation [pu]; 1 (the
        default) is a reservoir at the rated head, the paper's penstock. From a plant's
        waterway (:mod:`.waterway`) it is the manifold head.
    """
    # h - 0.0 == h and H - 1.0 are the paper's expressions to the bit for a reservoir inlet
    h = head - (inlet_head - 1.0) if formulation == DEVIATION else head - inlet_head
    return -h / T_w
