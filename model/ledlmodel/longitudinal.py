"""Longitudinal rigid-body dynamics: short period and phugoid about trim at 7.8 m/s.

Small-perturbation equations in stability axes (textbook form, e.g. Etkin & Reid),
states u (m/s), alpha (rad), q (rad/s), theta (rad), h (m):

    u'     = Xu u_a + Xa alpha_a - g cos(gamma0) theta + dT / m
    alpha' = (Zu u_a + Za alpha_a + Zq q + Zde de) / V + q - g sin(gamma0) / V theta
             - F_up / (m_z V)
    q'     = Ma alpha_a + Madot alpha' + Mq q + Mde de + M_ped / Iy
    theta' = q
    h'     = V (theta - alpha)

u_a = u - u_g and alpha_a = alpha - w_g / V are the air-relative perturbations (gusts
enter the aerodynamic terms only). Z terms divide by m_z = m + heave apparent mass
(the seed insists apparent mass be included consistently). Thrust: a pedalling pilot
delivers roughly constant power, T = P / V, so dT/du = -T0 / V = -D0 / V; unpowered the
aircraft glides at gamma0 = -atan(CD / CL) with no thrust.

    Xu = -(qbar S / (m V)) (2 CD + [CD if powered])    Xa = (qbar S / m)(CL - CDa)
    Zu = -(qbar S / m_z) 2 CL / V                     Za = -(qbar S / m_z)(CLa + CD)
    Zq = -(qbar S / m_z)(c / 2V) CLq                  Zde = -(qbar S / m_z) CLde
    Ma = qbar S c Cma / Iy, Mq = qbar S c (c / 2V) Cmq / Iy, Madot likewise, Mde.
"""

import math

from .linsys import sig
from .params import G

STATES = ("u", "alpha", "q", "theta", "h")


def build(sys, P, gust, elevator, heave_force, pitch_moment, thrust):
    """Add the longitudinal states to sys.

    gust: Sigs 'u' (m/s, +forward) and 'w' (m/s, +down); elevator: Sig (rad, effective
    after lag and tail boom); heave_force (N, +up), pitch_moment (N m), thrust (N).
    Returns derived signals: 'nz' (load-factor increment, g), 'fx' (m/s^2),
    'alpha_air', 'u_air', 'lift' (aerodynamic lift increment, N).
    """
    af, lo = P.airframe, P.longitudinal
    V, c = af.speed, af.chord
    m, mz = af.mass, af.mass + af.heave_apparent_mass
    qS = af.qbar * af.area
    CL, CD = af.CL, af.CD
    c_2v = c / (2.0 * V)
    gam0 = P.gamma0
    drag_factor = 3.0 if P.pilot.powered else 2.0

    sys.state(*STATES)
    u_a = sig("u") - gust["u"]
    a_a = sig("alpha") - gust["w"] * (1.0 / V)

    sys.add("u", u_a, -qS / (m * V) * drag_factor * CD)
    sys.add("u", a_a, qS / m * (CL - lo.CDalpha))
    sys.add("u", "theta", -G * math.cos(gam0))
    sys.add("u", thrust, 1.0 / m)

    Z = u_a * (-qS / mz * 2.0 * CL / V) + a_a * (-qS / mz * (lo.CLalpha + CD)) \
        + sig("q") * (-qS / mz * c_2v * lo.CLq) + elevator * (-qS / mz * lo.CLde)
    sys.add("alpha", Z, 1.0 / V)
    sys.add("alpha", "q")
    sys.add("alpha", "theta", -G * math.sin(gam0) / V)
    sys.add("alpha", heave_force, -1.0 / (mz * V))
    alpha_dot = sys.deriv("alpha")

    k = qS * c / af.Iy
    sys.add("q", a_a, k * lo.Cmalpha)
    sys.add("q", alpha_dot, k * c_2v * lo.Cmalphadot)
    sys.add("q", "q", k * c_2v * lo.Cmq)
    sys.add("q", elevator, k * lo.Cmde)
    sys.add("q", pitch_moment, 1.0 / af.Iy)
    sys.add("theta", "q")
    sys.add("h", "theta", V)
    sys.add("h", "alpha", -V)

    nz = (sig("q") - alpha_dot) * (V / G)          # kinematic: V (q - alpha') / g
    lift = nz * (mz * G) - heave_force             # aerodynamic part of it, N
    fx = sys.deriv("u") + sig("theta") * (G * math.cos(gam0))
    return {"nz": nz, "fx": fx, "alpha_air": a_a, "u_air": u_a, "lift": lift,
            "alpha_dot": alpha_dot}


def trim(P):
    """Trim quantities for the truth file and the docs."""
    af = P.airframe
    return {
        "V": af.speed, "qbar": af.qbar, "CL": af.CL, "CD": af.CD,
        "alpha0_deg": P.alpha_trim_deg, "gamma0_deg": math.degrees(P.gamma0),
        "theta0_deg": math.degrees(P.theta0),
        "power_W": af.qbar * af.area * af.CD * af.speed,
        "L_over_D": af.CL / af.CD,
    }
