"""Lateral-directional rigid-body dynamics: the seed's pEst equations, linearised.

The seed (Sec. III, "Rigid Aircraft Parameter Identification") writes, in degrees
(R = 57.3 deg/rad):

    beta' = p sin(alpha) - r cos(alpha) + qbar S R / (m V) Cy
            + g R / V [cos(beta) cos(theta) sin(phi) - sin(beta)(cos(theta) cos(phi) sin(alpha)
                                                            - sin(theta) cos(alpha))]
    Ix p' = qbar S b Cl R + qr (Iy - Iz) / R
    Iz r' = qbar S b Cn R + pq (Ix - Iy) / R
    C. = C.0 + C.beta beta + b / (2 V R) (C.r r + C.p p) + C.dR x_lag

Here in radians and SI, linearised about wings-level trim at alpha0, theta0 = alpha0 +
gamma0 (gamma0 = 0 in powered level flight, the L/D glide angle when unpowered): the
gravity bracket becomes cos(theta0) phi + sin(gamma0) beta, the inertia-coupling
products are second order and drop. Added to
the seed's rudder-only set: aileron terms (Clda, Cnda), the p and r derivatives the seed
lists but did not estimate, gust inputs (aerodynamic terms see beta - v_g/V and p - p_g,
kinematic terms do not), and the pedalling rolling moment. Kinematics: phi' = p +
tan(theta0) r, psi' = r / cos(theta0).
"""

import math

from .linsys import sig
from .params import G, R


STATES = ("beta", "p", "r", "phi", "psi")


def coefficients(la, b_2v, beta_air, p_air, r, dr, da):
    """Cy, Cl, Cn as Sigs (per-degree derivatives converted with R)."""
    def c(Cb, Cp, Cr, Cdr, Cda):
        return beta_air * (Cb * R) + p_air * (Cp * b_2v) + r * (Cr * b_2v) \
            + dr * (Cdr * R) + da * (Cda * R)
    Cy = c(la.Cybeta, la.Cyp, la.Cyr, la.Cydr, 0.0)
    Cl = c(la.Clbeta, la.Clp, la.Clr, la.Cldr, la.Clda)
    Cn = c(la.Cnbeta, la.Cnp, la.Cnr, la.Cndr, la.Cnda)
    return Cy, Cl, Cn


def build(sys, P, gust, rudder, aileron, roll_moment):
    """Add the lateral states to sys.

    gust: dict of Sigs for 'v' (m/s, +right) and 'p' (rad/s); rudder, aileron: Sigs of
    the effective deflections (rad) after lags and the tail boom; roll_moment: Sig (N m).
    Returns a dict of derived signals (Cy, Cl, Cn, side specific force 'fy' in m/s^2).
    """
    af, la = P.airframe, P.lateral
    V, b = af.speed, af.span
    qS = af.qbar * af.area
    a0 = P.alpha_trim_deg * math.pi / 180.0
    th0 = P.theta0
    gam0 = P.gamma0
    b_2v = b / (2.0 * V)
    sys.state(*STATES)
    beta_air = sig("beta") - gust["v"] * (1.0 / V)
    p_air = sig("p") - gust["p"]
    Cy, Cl, Cn = coefficients(la, b_2v, beta_air, p_air, sig("r"), rudder, aileron)

    sys.add("beta", "p", math.sin(a0))
    sys.add("beta", "r", -math.cos(a0))
    sys.add("beta", Cy, qS / (af.mass * V))
    sys.add("beta", "phi", G / V * math.cos(th0))
    sys.add("beta", "beta", G / V * math.sin(gam0))
    sys.add("p", Cl, qS * b / af.Ix)
    sys.add("p", roll_moment, 1.0 / af.Ix)
    sys.add("r", Cn, qS * b / af.Iz)
    sys.add("phi", "p")
    sys.add("phi", "r", math.tan(th0))
    sys.add("psi", "r", 1.0 / math.cos(th0))
    fy = Cy * (qS / af.mass)
    return {"Cy": Cy, "Cl": Cl, "Cn": Cn, "fy": fy, "beta_air": beta_air,
            "p_air": p_air}


def steady_turn(P, rudder_deg):
    """Steady state for a held rudder (rad-based linear model, no gusts).

    Solves beta' = p' = r' = phi' = 0 for (beta, p, r, phi). Returns degrees and deg/s.
    """
    import numpy as np
    from .linsys import LinSys
    s = LinSys()
    s.input("dr", "da", "vg", "pg", "L")
    build(s, P, {"v": sig("vg"), "p": sig("pg")}, sig("dr"), sig("da"), sig("L"))
    A, B = s.matrices()
    idx = [s.states.index(n) for n in ("beta", "p", "r", "phi")]
    Ar = A[np.ix_(idx, idx)]
    br = B[idx, s.inputs.index("dr")] * (rudder_deg / R)
    x = np.linalg.solve(Ar, -br)
    return dict(zip(("beta", "p", "r", "phi"), x * R))

