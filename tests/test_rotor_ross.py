"""Cross-check with ROSS (petrobras/ross, ``ross-rotordynamics``) on an equivalent linear rotor.

The equivalent rotor: a rigid, massless shaft of two 1-m beam elements (E = 2.1e17 Pa,
rho = 1e-3 kg/m^3, 1-m diameter: bending stiffness ~6e16 N/m against 1e8 N/m at the bearings)
carrying one disk of mass M_s = m1 + m2 + m_f at the middle node, with Id = M_s/100 kg m^2 and
Ip = 2 Id (the tilting modes then lie near 60-100 rad/s, far from the lateral pair), on two
identical bearings at the end nodes, each with half of the lumped shaft's coefficients written
from the physics formulas at the centre (not from hydrocosim's linearisation):

    kxx = kyy = (k1 + k2 - kappa(0) + K0 H - m_f tau0^2 w^2)/2,   kxy = -kyx = k_c/2,
    k_c = pi sigma + tau0 w D0 sqrt(H),   cxx = cyy = (c + D0 sqrt(H) + 2 pi sigma)/2,
    cxy = -cyx = tau0 m_f w,

sigma = mu w R_b L_b (R_b/h_oil)^2 (L_b/2R_b)^2 (the literal oil film's small-orbit damping
2 pi sigma and cross-coupled stiffness pi sigma) and kappa(0) the UMP stiffness at the centre.
The disk centred between equal bearings decouples translation from tilt, so ROSS's two lowest
modes are the lateral forward and backward whirl of hydrocosim's two-DOF shaft.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from hydrocosim.unit.rotor import rotor_analysis, shaft_parameters

pytestmark = pytest.mark.extra("crosscheck")


@pytest.fixture(scope="module")
def rs():
    """ROSS (of the extra ``crosscheck``; its import takes ~9 s, so only when this test runs)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import ross

    return ross


def _bearing_coefficients(p, speed: float) -> dict[str, float]:
    w = p.omega_r * speed
    sigma = p.mu * w * p.R_b * p.L_b * (p.R_b / p.h_oil) ** 2 * (p.L_b / (2 * p.R_b)) ** 2
    kappa0 = p.R * p.L * math.pi * p.k_j**2 * p.I_j**2 * p.mu0 / (2 * p.delta0**3)
    k = p.k1 + p.k2 - kappa0 + p.K0 - p.m_f * (p.tau0 * w) ** 2
    kc = math.pi * sigma + p.tau0 * w * p.D0
    c = p.c + p.D0 + 2 * math.pi * sigma
    g = 2 * p.tau0 * p.m_f * w
    half = {"kxx": k, "kyy": k, "kxy": kc, "kyx": -kc, "cxx": c, "cyy": c, "cxy": g, "cyx": -g}
    return {name: value / 2 for name, value in half.items()}


def _ross_rotor(rs, p, speed: float):
    material = rs.Material(name="rigid_massless", rho=1e-3, E=2.1e17, Poisson=0.3)
    shaft = [rs.ShaftElement(L=1.0, idl=0.0, odl=1.0, material=material, n=i) for i in range(2)]
    ms = p.m1 + p.m2 + p.m_f
    disk = rs.DiskElement(n=1, m=ms, Id=ms / 100, Ip=ms / 50)
    coeffs = _bearing_coefficients(p, speed)
    bearings = [rs.BearingElement(n=n, **coeffs) for n in (0, 2)]
    return rs.Rotor(shaft, [disk], bearings)


@pytest.mark.slow
def test_ross_natural_frequencies_and_log_decrements_agree_within_2_percent(rs):
    p = shaft_parameters("table1")
    speeds = [0.25, 0.4238, 1.0, 2.0]
    ours = rotor_analysis("table1", speeds=speeds).frame
    for k, speed in enumerate(speeds):
        rotor = _ross_rotor(rs, p, speed)
        assert rotor.m == pytest.approx(p.m1 + p.m2 + p.m_f, rel=1e-6)  # the shaft is massless
        modal = rotor.run_modal(speed=p.omega_r * speed, num_modes=8)
        wd, logdec, whirl = modal.wd[:2], modal.log_dec[:2], list(modal.whirl_direction()[:2])
        assert sorted(whirl) == ["Backward", "Forward"]
        row = ours.iloc[k]
        for name, prefix in (("Forward", "fw"), ("Backward", "bw")):
            j = whirl.index(name)
            ross_wd, ross_dec = float(wd[j]), float(logdec[j])
            assert ross_wd == pytest.approx(row[f"{prefix}_frequency_rad_s"], rel=0.02)
            assert ross_dec == pytest.approx(row[f"{prefix}_log_decrement"], rel=0.02)
            # in fact they agree to the finite differences' accuracy
            assert ross_wd == pytest.approx(row[f"{prefix}_frequency_rad_s"], rel=1e-6)
        # ROSS's third mode (tilt) is far above: the lateral pair is cleanly separated
        assert float(modal.wd[2]) > 5 * float(np.max(wd))
