"""The short period (with the speed it trades), rigid and with an elevator lag.

Small perturbations about a trimmed glide at speed V, angle of attack alpha0 and flight
path gamma0, stability axes (Klein & Morelli ch. 3; Etkin & Reid), written from the
textbook, not from any simulator. States u (m/s), alpha (rad), q (rad/s), theta (rad);
derivatives per radian, the rate derivatives per radian of qc/2V (c = S/b):

    dCL   = CL_alpha a + CL_q c/2V q + CL_de de + 2 CL0 u/V     (CL0 = m g / qS, trim)
    u'    = qS/m [(CL0 - CD_alpha) a - 2 CD0 u/V] - g cos(g0) theta     (3 CD0 powered)
    alpha'= -qS/(m_z V) (dCL + CD0 a) + q - g sin(g0)/V theta
    q'    = qSc/Iy [Cm0 + Cm_alpha a + c/2V (Cm_q' q + Cm_alphadot alpha') + Cm_de de]
    theta'= q
    lag:    de' = (elevator - de) / tau_e                (rigid: de = elevator)

m_z = m + the heave apparent mass (the seed: include it consistently); a = alpha -
alpha_g is the angle of attack the air sees (alpha_g, a vertical gust over V, is a state
of the filter-error model only, correlated for altitude / V seconds, else 0).

A short period sees Cm_q' and Cm_alphadot only as their sum (alpha' ~ q): `Cm_q` here
IS that sum, the pitch damping the manoeuvre identifies. The model splits it by the
tail's downwash gradient eps (aircraft constant): Cm_alphadot = eps/(1 + eps) Cm_q,
Cm_q' = Cm_q/(1 + eps), so that Cm_alpha stays the static stability: on so light an
aircraft (rho S c / 4 m_z ~ 0.05) an unsplit sum would move Cm_alpha by
Cm_alphadot (c/2V) Z_alpha/V, more than its own size.

Outputs, in the recorded units:

    alpha (degree)      R (a - x_alpha q / V)        vane x_alpha ahead of the CG
    q (degree/s)        R q                          pitch gyro (longitudinal mount)
    nz (m s-2)          V (q - alpha') + x_a q' + g bias_nz    normal accelerometer at x_a
    airspeed (m/s)      u + bias_airspeed

bias_nz is in g and absorbs the 1 g of trim, bias_airspeed the trim speed.
"""
import math

import numpy as np

from ...vocab import G0
from .model import R, StateSpace

NAME = "longitudinal"
STATES = ("u", "alpha", "q", "theta")
INPUTS = ("elevator",)
OUTPUTS = ("alpha", "q", "nz", "airspeed")
# the normal accelerometer rides the first symmetric wing bending (Table 4: 0.56 Hz),
# which a doublet at the short period (~0.8 Hz) excites: on the flight model that
# ringing is ~40 % of the rigid response and, fitted without the heave mode below,
# moved CL_de by 4-5 bounds and the vane by 4 (docs/ESTIMATION.md)


def default_outputs(active_inputs):
    return OUTPUTS
OUTPUT_UNITS = {"alpha": "degree", "q": "degree/s", "nz": "m s-2", "airspeed": "m/s"}
BIAS_UNITS = {"alpha": "degree", "q": "degree/s", "nz": "g", "airspeed": "m/s"}
GUST_OUTPUT = "alpha"         # the vane that sees the gusts (estimator.air_colour)
BIAS_FACTOR = {"nz": G0}
BIAS_TYPICAL = {"alpha": 1.0, "q": 0.5, "nz": 0.01, "airspeed": 0.5}

# name: (prior, typical size). Not in the seed: lifting-line and tail-volume estimates
# for the seed's geometry (AR 39.4, a 3.4 m^2 stabiliser ~6 m aft), stated in
# ESTIMATION.md; they are starting values, the data decide. The typical size is the
# prior's own (a bound larger than the value itself: not identified).
AERO = {
    "CL_alpha":  (6.0,    6.0),     # per rad: Helmbold 2 pi A / (2 + sqrt(A^2 + 4)) + tail
    "CL_q":      (7.0,    7.0),     # per rad of qc/2V: 2 a_t V_H
    "CL_de":     (0.5,    0.5),     # per rad: a_t S_t / S
    "CD_alpha":  (0.1,    0.1),     # per rad: induced drag 2 CL CL_alpha / (pi e A)
    "Cm0":       (0.0,    0.01),
    "Cm_alpha":  (-1.0,   1.0),     # per rad: -static margin x CL_alpha
    "Cm_q":      (-40.0,  40.0),    # per rad of qc/2V: Cm_q + Cm_alphadot
    "Cm_de":     (-3.0,   3.0),     # per rad: -a_t V_H
    "tau_e":     (0.3,    0.1),     # s, the elevator's lag (the seed's starting value)
    "alpha_vane_x": (None, 2.0),    # m: where the angle-of-attack vane reads
    # the normal accelerometer's mount rides the first symmetric wing bending (Table 4,
    # mode 7), which the load factor drives: the reading adds gain x the mode's
    # acceleration (s^2)
    "heave_mode_gain": (0.0, 0.02),
    "heave_mode_zeta": (0.2, 0.2),
}
LAGS = ("tau_e",)
BOUNDS = {"tau_e": (0.005, 3.0), "heave_mode_zeta": (0.02, 2.0)}
START_AT_TYPICAL = ("heave_mode_gain",)
# parameters that only an output shows (left out when it is not fitted)
OUTPUT_PARAMS = {"nz": ("heave_mode_gain", "heave_mode_zeta")}
FEM_LEAVES_OUT = ()
SEED_NAMES = ("CL_alpha", "CL_q", "CL_de", "Cm0", "Cm_alpha", "Cm_q", "Cm_de", "tau_e")
UNITS = {n: "per rad" for n in AERO}
UNITS.update(CL_q="per rad of qc/2V", Cm_q="per rad of qc/2V (Cm_q + Cm_alphadot)",
             Cm0="1", tau_e="s", alpha_vane_x="m", heave_mode_gain="s^2",
             heave_mode_zeta="1")
CONVENTIONS = ("derivatives per radian, rate derivatives per radian of qc/2V; Cm_q is "
               "Cm_q + Cm_alphadot (the pitch damping a short period identifies); tau_e "
               "in s; bias_nz in g (absorbs the 1 g of trim)")

# The short period's own derivatives, the elevator's, the vane's position and the
# output biases (bias_alpha is the trim: Cm0 with it would be the same thing twice).
# CL_q too: the tail's lift with pitch rate is 40 % of q in alpha' on this aircraft, and
# held at its prior (7 against the flight model's 8) it moved CL_de by 4 bounds; the
# normal accelerometer sees it. CD_alpha stays at its prior (it acts only through the
# phugoid).
COMMON = ("CL_alpha", "CL_q", "Cm_alpha", "Cm_q", "alpha_vane_x", "heave_mode_gain",
          "heave_mode_zeta", "bias_alpha", "bias_q", "bias_nz", "bias_airspeed")
FOR_INPUT = {"rigid": {"elevator": ("CL_de", "Cm_de")},
             "lag": {"elevator": ("CL_de", "Cm_de", "tau_e")}}
MODELS = ("lag", "rigid")


def free_set(kind, active_inputs):
    out = list(COMMON)
    if "elevator" in active_inputs:
        out += FOR_INPUT[kind]["elevator"]
    return out


def priors(aircraft):
    out = {n: v[0] for n, v in AERO.items()}
    out["alpha_vane_x"] = aircraft.alpha_vane_x
    return out


def n_states(kind, gusts=False):
    return len(STATES) + (1 if kind == "lag" else 0) + (1 if gusts else 0)


def input_lags(kind):
    return [(4, 0)] if kind == "lag" else []


def initial_state(z0, outputs):
    """(u, alpha, q, theta) first guess: perturbations start at 0 but for the pitch rate
    (biases take up the trim values)."""
    q = z0[outputs.index("q")] / R if "q" in outputs else 0.0
    return np.array([0.0, 0.0, q, 0.0])


def output_lags(theta, outputs):
    return np.zeros(len(outputs))


def gust_time(ac, cond):
    return ac.altitude / cond.speed


def noise(kind, gusts, ac, cond):
    """Process noise: (name, state index, typical intensity). The axial gust is part of
    u (3 sigma_u^2 V / L_u ~ 0.04 (m/s)^2/s in calm dawn air); alpha and q take white
    noise; the vertical gust over V is a first-order state (altitude / V), variance
    ~3e-5 rad^2 in calm air."""
    out = [("u", 0, 0.04), ("alpha", 1, 1e-4), ("q", 2, 1e-3)]
    if gusts:
        out.append(("vertical_gust", n_states(kind, True) - 1, 1.5e-4))
    return out


def matrices(kind, theta, ac, cond, outputs=OUTPUTS, gusts=False):
    """The continuous StateSpace (states SI/rad, input rad, outputs in recorded units)."""
    V = cond.speed
    qS = 0.5 * ac.rho * V * V * ac.area
    c2v = ac.chord / (2.0 * V)
    m, mz = ac.mass, ac.mass + ac.heave_apparent_mass
    CL0 = m * G0 * math.cos(cond.gamma0) / qS
    CD0 = CL0 / ac.lift_to_drag
    n_base = n_states(kind, gusts)
    flex = theta.get("heave_mode_gain", 0.0) != 0.0
    n = n_base + (2 if flex else 0)      # the wing-bending states go last
    iu, ia, iq, ith = range(4)
    ide = 4 if kind == "lag" else None
    ig = n_base - 1 if gusts else None
    A, B, e = np.zeros((n, n)), np.zeros((n, 1)), np.zeros(n)

    def air(row, k):               # k times the aerodynamic alpha, a = alpha - alpha_g
        row[ia] += k
        if ig is not None:
            row[ig] -= k

    def elevator(row_x, row_u, k):
        if ide is not None:
            row_x[ide] += k
        else:
            row_u[0] += k

    drag = 3.0 if ac.powered else 2.0
    air(A[iu], qS / m * (CL0 - theta["CD_alpha"]))
    A[iu, iu] = -qS / (m * V) * drag * CD0
    A[iu, ith] = -G0 * math.cos(cond.gamma0)
    kz = -qS / (mz * V)
    air(A[ia], kz * (theta["CL_alpha"] + CD0))
    A[ia, iq] = kz * c2v * theta["CL_q"] + 1.0
    A[ia, iu] = kz * 2.0 * CL0 / V
    A[ia, ith] = -G0 * math.sin(cond.gamma0) / V
    elevator(A[ia], B[ia], kz * theta["CL_de"])
    eps = ac.downwash_gradient
    km = qS * ac.chord / ac.Iy
    alpha_dot = km * c2v * theta["Cm_q"] * eps / (1.0 + eps)
    air(A[iq], km * theta["Cm_alpha"])
    A[iq, iq] = km * c2v * theta["Cm_q"] / (1.0 + eps)
    elevator(A[iq], B[iq], km * theta["Cm_de"])
    e[iq] = km * theta["Cm0"]
    A[iq] += alpha_dot * A[ia]             # the alpha' term: alpha' is a row of A
    B[iq] += alpha_dot * B[ia]
    A[ith, iq] = 1.0
    if ide is not None:
        tau = max(theta["tau_e"], 1e-4)
        A[ide, ide], B[ide, 0] = -1.0 / tau, 1.0 / tau
    if ig is not None:
        A[ig, ig] = -1.0 / gust_time(ac, cond)
    # the load factor at the CG (m s-2): V (q - alpha')
    n_x, n_u, n_e = -V * A[ia], -V * B[ia], -V * e[ia]
    n_x[iq] += V
    if flex:                   # eta'' + 2 zeta w eta' + w^2 eta = w^2 n
        ie, ied = n_base, n_base + 1
        w = 2.0 * math.pi * ac.heave_mode_hz
        A[ie, ied] = 1.0
        A[ied] += w * w * n_x
        B[ied] += w * w * n_u
        e[ied] += w * w * n_e
        A[ied, ie] -= w * w
        A[ied, ied] -= 2.0 * theta["heave_mode_zeta"] * w

    rows_C, rows_D, const = [], [], []
    for name in outputs:
        c, d, k = np.zeros(n), np.zeros(1), 0.0
        if name == "alpha":
            x_v = theta.get("alpha_vane_x")
            air(c, R)
            c[iq] -= R * (ac.alpha_vane_x if x_v is None else x_v) / V
        elif name == "q":
            c[iq] = R
        elif name == "nz":
            c = n_x + ac.accel_x * A[iq]
            d = n_u + ac.accel_x * B[iq]
            k = n_e + ac.accel_x * e[iq]
            if flex:
                c = c + theta["heave_mode_gain"] * A[n_base + 1]
                d = d + theta["heave_mode_gain"] * B[n_base + 1]
                k = k + theta["heave_mode_gain"] * e[n_base + 1]
        elif name == "airspeed":
            c[iu] = 1.0
        else:
            raise ValueError(f"unknown output {name!r}")
        rows_C.append(c)
        rows_D.append(d)
        const.append(k)
    return StateSpace(A=A, B=B, e=e, C=np.array(rows_C), D=np.array(rows_D),
                      k=np.array(const))
