"""The elastic penstock's MOC against an independent solver, RTHYM-MOC (C++ core, PyPI
``rthym-moc``, of the extra ``crosscheck``), on the same reservoir-pipe-valve closure.

The line: reservoir 300 ft, 4000 ft of 12-inch pipe, 1000 gpm, steady friction as RTHYM's
distributed minor loss K = f L/D = 80 (its Hazen-Williams term made negligible with C = 1e6,
unsteady friction off: ``k_bru = 0``, ``usf_tau = dt``), a terminal valve into a constant head
with RTHYM's loss law K(s) = (100/s)^2 - 1 on the pipe's velocity head, closed linearly from
100 % in T_c. RTHYM works in US units with g = 32.2 ft/s^2 and sets the wave speed to
L/(N dt) (here 4000 ft/s, N = 100); our functions take the same line in SI with the same g.

RTHYM-MOC 0.4.1 labels its k-th record with the time (k + 1) dt although the first record is
the initial state (its head equals the steady head exactly), so the records are compared by
index with our time levels k dt.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from extras import importorskip

from hydrocosim.fmus.physics import moc

rthym_moc = importorskip("rthym_moc", "crosscheck")

FT = 0.3048
G = 32.2 * FT  # RTHYM's g
LENGTH_FT, DIAMETER_IN, FLOW_GPM, MINOR_LOSS, RESERVOIR_FT = 4000.0, 12.0, 1000.0, 80.0, 300.0
DT, REACHES = 0.01, 100


def _steady_loss_ft() -> float:
    area = math.pi * (DIAMETER_IN / 12.0) ** 2 / 4.0
    v = FLOW_GPM * rthym_moc.GPM_TO_CFS / area
    return MINOR_LOSS * v * v / (2.0 * 32.2)


def rthym_valve_head(closing_time: float, end: float) -> np.ndarray:
    """Head at the valve [m] per time level of RTHYM-MOC."""
    solver = rthym_moc.MOCSolver()
    res = rthym_moc.NodeInput()
    res.id, res.type, res.elevation, res.head = "R1", "PressureBoundary", 0.0, RESERVOIR_FT
    solver.add_node(res)
    valve = rthym_moc.NodeInput()
    valve.id, valve.type, valve.elevation = "V1", "Valve", 0.0
    valve.diameter, valve.current_setting = DIAMETER_IN, 100.0
    valve.head = RESERVOIR_FT - _steady_loss_ft()
    solver.add_node(valve)
    pipe = rthym_moc.PipeInput()
    pipe.id, pipe.from_node, pipe.to_node = "P1", "R1", "V1"
    pipe.length, pipe.diameter, pipe.roughness = LENGTH_FT, DIAMETER_IN, 1e6
    pipe.minor_loss, pipe.flow_gpm = MINOR_LOSS, FLOW_GPM
    solver.add_pipe(pipe)
    solver.set_valve_schedule("V1", [(0.0, 100.0), (closing_time, 0.0)])
    out = solver.run(total_time=end, dt=DT, p_vapor_psi=-1e9, usf_tau=DT, k_bru=0.0)
    return np.asarray(out["node_head"]["V1"]) * FT


def our_valve_head(closing_time: float, end: float) -> np.ndarray:
    """Head at the valve [m] per time level of :mod:`hydrocosim.fmus.physics.moc`."""
    L = LENGTH_FT * FT
    a = L / (REACHES * DT)
    D = DIAMETER_IN * 0.0254
    A = math.pi * D * D / 4.0
    Q0 = FLOW_GPM * rthym_moc.GPM_TO_CFS * FT**3
    B = moc.characteristic_impedance(a, A, G)
    R = moc.friction_coefficient(MINOR_LOSS * D / L, L / REACHES, D, A, G)
    H_res = RESERVOIR_FT * FT
    H_down = H_res - REACHES * R * Q0 * Q0
    H, Q = moc.steady_state(REACHES, H_res, Q0, R)
    heads = [H[-1]]
    for k in range(1, round(end / DT) + 1):
        s = max(0.0, 100.0 * (1.0 - k * DT / closing_time))
        loss = math.inf if s <= 0.0 else ((100.0 / s) ** 2 - 1.0) / (2.0 * G * A * A)
        H, Q, _ = moc.moc_step(
            H,
            Q,
            B,
            R,
            lambda cm: moc.reservoir_boundary(cm, B, H_res),
            lambda cp, loss=loss: moc.valve_boundary(cp, B, H_down, loss),
        )
        heads.append(H[-1])
    return np.array(heads)


@pytest.mark.parametrize("closing_time", [0.5, 1.0, 4.0])
def test_head_history_at_the_valve_agrees_with_rthym_moc(closing_time):
    """Closures faster (0.5 s, 1 s) and slower (4 s) than 2L/a = 2 s, 8 s (two periods)."""
    end = 8.0
    peer = rthym_valve_head(closing_time, end)
    ours = our_valve_head(closing_time, end)
    n = min(len(peer), len(ours))
    assert n >= round(end / DT)
    peer, ours = peer[:n], ours[:n]
    assert peer[0] == pytest.approx(ours[0], abs=1e-9)  # both start steady
    peak = ours.max()
    assert peak > 1.9 * ours[0]  # a real water hammer: the head more than doubles
    assert np.max(np.abs(peer - ours)) <= 0.01 * peak
    assert peer.max() == pytest.approx(peak, rel=0.01)
