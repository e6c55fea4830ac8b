"""The seed's lateral-directional equations (pEst, Sec. III), rigid and with control lags.

Written from the seed's text, not from any simulator. The seed works in degrees with
R = 57.3 deg/rad: beta and control derivatives are per degree, rate derivatives per
radian of pb/2V (b/(2VR) times a rate in deg/s). Here the states are radians and SI and
the derivatives keep the seed's units, so R appears where a per-degree derivative meets
a radian. Linearised about wings-level flight at alpha0 on a flight path gamma0
(theta0 = alpha0 + gamma0); the inertia-coupling products qr, pq of the seed are second
order and drop:

    beta' = sin(a0) p - cos(a0) r + qS/(mV) Cy + g/V cos(th0) phi + g/V sin(g0) beta
    p'    = qSb Cl / Ix          r' = qSb Cn / Iz          phi' = p + tan(th0) r
    C.    = C.0 + C.beta R beta + b/2V (C.p (p - p_g) + C.r r) + C.dr R dr + C.da R da
    lag:    dr' = (rudder - dr) / tau,  da' = (aileron - da) / tau_a   (rigid: none)

beta is the sideslip the air sees (a side gust is part of it); p_g, the roll gust the
spanwise field of vertical gusts makes, exists only in the filter-error model (a state
driven by noise, correlated for altitude / V seconds) and is 0 otherwise.

Outputs, in the recorded units (the seed's z = [beta, p, r, a_y, tail side]):

    beta (degree)     R (beta + x_vane r / V)          vane x_vane ahead of the CG
    p, r (degree/s)   R p, R r
    ay (m s-2)        qS/m Cy + r' x_a - p' z_a + g bias_ay      (f + w' x r_a)
    tail_side (N m)   qS l R (Cy_dr dr + Cy_beta beta) + bias    (the seed's equation)

plus each output's bias (`bias_<output>`; bias_ay in g as Table 6).
"""
import math

import numpy as np

from ...vocab import G0
from .model import R, StateSpace

NAME = "lateral"
STATES = ("beta", "p", "r", "phi")
INPUTS = ("rudder", "aileron")
OUTPUTS = ("beta", "p", "r", "ay", "tail_side")


def default_outputs(active_inputs):
    """The outputs fitted unless --outputs says otherwise. Not the roll gyro where the
    ailerons move: they load the wing directly and the gyro's mount rides its first
    asymmetric bending (Table 4, 0.88 Hz), on the flight model as large as the rigid
    roll rate itself at +-15 deg; not the tail gauge without rudder input: it then sees
    only sideslip through the boom's own bending (docs/ESTIMATION.md, "Ailerons")."""
    out = list(OUTPUTS)
    if "aileron" in active_inputs:
        out.remove("p")
    if "rudder" not in active_inputs:
        out.remove("tail_side")
    return tuple(out)

OUTPUT_UNITS = {"beta": "degree", "p": "degree/s", "r": "degree/s", "ay": "m s-2",
                "tail_side": "N m"}
BIAS_UNITS = {"beta": "degree", "p": "degree/s", "r": "degree/s", "ay": "g",
              "tail_side": "N m"}
GUST_OUTPUT = "beta"          # the vane that sees the gusts (estimator.air_colour)
BIAS_FACTOR = {"ay": G0}           # bias unit -> output unit
BIAS_TYPICAL = {"beta": 1.0, "p": 0.5, "r": 0.5, "ay": 0.01, "tail_side": 5.0}

# Every model parameter, seed units, with its prior (the seed's QUADPAN column of Table
# 6 where it has one) and a typical size (what "order one" means when scaling, and the
# yardstick for "not identified"). Rate derivatives without a QUADPAN value: strip-
# theory guesses for a slow, high-aspect-ratio glider, stated as such in ESTIMATION.md.
AERO = {
    #  name      prior      typical
    "Cy0":     (0.0,       0.01),
    "Cy_beta": (-0.0070,   0.005),
    "Cy_p":    (0.0,       0.02),     # fin: 2 z_f/b |Cy_beta| ~ 0.013 per rad
    "Cy_r":    (0.0,       0.1),      # fin: 2 l_f/b |Cy_beta| ~ 0.08 per rad
    "Cy_dr":   (0.0053,    0.004),
    "Cy_da":   (0.0,       0.002),
    "Cl0":     (0.0,       0.001),
    "Cl_beta": (-0.0017,   0.001),
    "Cl_p":    (-0.79,     0.5),
    "Cl_r":    (0.211,     0.2),
    "Cl_dr":   (0.0,       0.0005),
    "Cl_da":   (0.0,       0.002),    # per degree; Fig. 6's roll rate wants ~0.003
    "Cn0":     (0.0,       0.0002),
    "Cn_beta": (0.00065,   0.0005),
    "Cn_p":    (0.0,       0.05),
    "Cn_r":    (-0.05,     0.05),
    "Cn_dr":   (-0.00095,  0.001),
    "Cn_da":   (0.0,       0.0015),   # per degree; adverse yaw (Fig. 6) is Cn_da < 0
    "tau":     (0.3,       0.1),      # s; the seed's starting value
    # s: the aileron's lag, like the rudder's (Wagner 3.3 c / 2U with the 0.9 m mean
    # chord: ~0.19 s); the seed's starting value for tau
    "tau_a":   (0.3,       0.1),
    # s: a first-order lag on the tail-side gauge alone (the boom bending between the
    # fin's load and the gauge; not in the seed's equations, estimated on request)
    "tail_lag": (0.0,      0.05),
    # m: where the sideslip vane effectively reads, ahead of the CG (prior: the
    # aircraft file's vane_x); estimable like a lag, since sidewash moves it too
    "vane_x":  (None,      2.0),      # vane booms are 0-3 m long
    # the roll gyro's mount rides the first asymmetric wing bending (Table 4, mode 9):
    # the mode, driven by the roll acceleration, adds gain x its rate to the gyro's p
    # (s^2; the seed's "noisy roll gyro"); estimated where the ailerons roll the aircraft
    "roll_mode_gain": (0.0,  0.01),
    "roll_mode_zeta": (0.2,  0.2),    # its damping ratio (the air damps wing bending)
    # the yaw gyro and the side accelerometer ride the tail boom's side bending (Table
    # 4, mode 11), which the fin's side force drives: the gyro reads its rate x
    # boom_r_gain (rad per unit fin side-force coefficient), the accelerometer its
    # acceleration x boom_ay_gain (m) [sizes: a few tenths of a mrad and a few mm of
    # mount motion at the fin's 0.01; estimated where the ailerons move]
    "boom_r_gain":  (0.0,  0.05),
    "boom_ay_gain": (0.0,  0.5),
}
LAGS = ("tau", "tau_a", "tail_lag")    # kept positive; started off 0
BOUNDS = {"tau": (0.005, 3.0), "tau_a": (0.005, 3.0), "tail_lag": (0.0, 3.0),
          "roll_mode_zeta": (0.02, 2.0)}
# a free one at 0 would not switch its mode on
START_AT_TYPICAL = ("roll_mode_gain", "boom_r_gain", "boom_ay_gain")
# parameters that only an output shows (left out when it is not fitted)
OUTPUT_PARAMS = {"p": ("roll_mode_gain", "roll_mode_zeta"), "tail_side": ("tail_lag",),
                 "r": ("boom_r_gain",), "ay": ("boom_ay_gain",)}
# outputs the filter-error method leaves out unless asked for: in turbulence the tail
# gauge reads mostly the boom's own bending (modes 11 and 8, which gusts excite); fitted,
# it moved vane_x and Cy_dr by ~2 bounds in calm dawn air and tau by up to 4 bounds
# (0.44 s) at three times the turbulence (docs/ESTIMATION.md)
FEM_LEAVES_OUT = ("tail_side",)
# what filter error estimates besides the default set (where the output is fitted):
# the roll gyro's wing bending, which turbulence excites (the wing's uneven gusts);
# without it the gyro's coloured innovations moved Cy_beta by up to 4.5 bounds at three
# times the default turbulence (docs/ESTIMATION.md)
FEM_ADDS = ("roll_mode_gain", "roll_mode_zeta")
SEED_NAMES = ("Cy0", "Cy_beta", "Cy_p", "Cy_r", "Cy_dr", "Cl0", "Cl_beta", "Cl_p", "Cl_r",
              "Cl_dr", "Cn0", "Cn_beta", "Cn_p", "Cn_r", "Cn_dr", "tau")
UNITS = {n: ("per degree" if n.endswith(("_beta", "_dr", "_da")) else
             "per rad of pb/2V" if n.endswith(("_p", "_r")) else "1") for n in AERO}
UNITS.update(tau="s", tau_a="s", tail_lag="s", vane_x="m", roll_mode_gain="s^2",
             roll_mode_zeta="1", boom_r_gain="rad", boom_ay_gain="m")
CONVENTIONS = ("beta and control derivatives per degree, rate derivatives per radian of "
               "pb/2V (R = 57.3 deg/rad, as pEst); tau, tau_a in s; bias_ay in g")

# What each model estimates unless told otherwise: Table 6's list plus Cn_r (yaw damping
# carries a rudder doublet and QUADPAN gives no value) and the tail-side bias, less
# Cl_p (the seed's lag fit kept it at QUADPAN's -0.79: roll subsidence takes ~0.06 s,
# so a doublet sees only Cl_beta/Cl_p and Cl_r/Cl_p) and Cy0 (a side force at zero
# sideslip looks exactly like the accelerometer's bias plus a bank angle). The lag
# model also estimates the tail gauge's own lag (tail_lag): without it the boom's
# bending, which only the gauge sees, is read as aerodynamic lag (+0.01 s on tau).
# Both estimate where the sideslip vane effectively reads (vane_x): a vane's r x / V
# term is 1 deg at 5 deg/s, and its effective position (sidewash) is rarely known.
# The control terms are estimated for the controls the manoeuvres move (FOR_INPUT).
COMMON = ("Cy_beta", "Cl0", "Cl_beta", "Cl_r", "Cn0", "Cn_beta", "Cn_r", "vane_x",
          "bias_ay", "bias_tail_side")
ROLL_MODE = ("roll_mode_gain", "roll_mode_zeta")
BOOM_MODE = ("boom_r_gain", "boom_ay_gain")
FOR_INPUT = {
    "rigid": {"rudder": ("Cy_dr", "Cn_dr"),
              "aileron": ("Cl_da", "Cn_da") + ROLL_MODE + BOOM_MODE},
    "lag": {"rudder": ("Cy_dr", "Cn_dr", "tau", "tail_lag"),
            "aileron": ("Cl_da", "Cn_da", "tau_a") + ROLL_MODE + BOOM_MODE},
}
MODELS = ("lag", "rigid")


def free_set(kind, active_inputs):
    """The default estimated set for the inputs the manoeuvres move. The boom's bending
    comes with the ailerons (they carry Cl_da and Cn_da to the yaw gyro and the side
    accelerometer, which ride it), not with the rudder alone: on rudder doublets at three
    times the default turbulence it let the filter-error bounds shrink 3x and put Cy_beta
    up to 14 bounds off (docs/ESTIMATION.md)."""
    out = list(COMMON)
    for name in INPUTS:
        if name in active_inputs:
            out += FOR_INPUT[kind][name]
    return out


def priors(aircraft):
    """name -> prior value, from the table and the aircraft's installation."""
    out = {n: v[0] for n, v in AERO.items()}
    out["vane_x"] = aircraft.vane_x
    return out


def n_states(kind, gusts=False):
    return len(STATES) + (2 if kind == "lag" else 0) + (1 if gusts else 0)


def input_lags(kind):
    """(state index, input index) of the lag states, which start at the recorded input."""
    return [(4, 0), (5, 1)] if kind == "lag" else []


def initial_state(z0, outputs):
    """A first guess of (beta, p, r, phi), rad, from the first sample of the outputs."""
    def first(name):
        return z0[outputs.index(name)] / R if name in outputs else 0.0
    return np.array([first("beta"), first("p"), first("r"), 0.0])


def output_lags(theta, outputs):
    """Lags (s) the model adds to its outputs: the tail gauge's own."""
    lags = np.zeros(len(outputs))
    if "tail_side" in outputs and theta.get("tail_lag", 0.0) > 0:
        lags[outputs.index("tail_side")] = theta["tail_lag"]
    return lags


def noise(kind, gusts, ac, cond):
    """The filter-error model's process noise: (name, state index, typical intensity).

    The side gust is part of beta: beta' gets -v_g'/V, nearly white above 1/T_v (0.05 Hz)
    for a Dryden gust, ~6e-4 rad^2/s in calm dawn air (3 sigma_v^2 / (L_v V)); p and r
    get white noise for whatever else pushes them; the roll gust p_g is a first-order
    process (altitude / V), variance ~2e-5 (rad/s)^2 in calm air.
    """
    out = [("beta", 0, 6e-4), ("p", 1, 5e-3), ("r", 2, 1e-5)]
    if gusts:
        out.append(("roll_gust", n_states(kind, True) - 1, 2e-5))
    return out


def mode_states(kind, theta, gusts=False):
    """name -> (eta, eta') state indices of the structural modes the model carries: the
    roll gyro's wing bending ("roll") and the tail boom's side bending ("boom"), each
    where a gain of its pickup is not 0."""
    out, k = {}, n_states(kind, gusts)
    for name, gains in (("roll", ("roll_mode_gain",)), ("boom", BOOM_MODE)):
        if any(theta.get(g, 0.0) != 0.0 for g in gains):
            out[name], k = (k, k + 1), k + 2
    return out


def settle_modes(kind, theta, gusts, A, B, x, u0):
    """The boom's bending at its quasi-static value for the initial state x (in place):
    a manoeuvre starts with the fin's side force already bending the boom."""
    ib = mode_states(kind, theta, gusts).get("boom")
    if ib is not None:
        ie, ied = ib
        x[ie] = 0.0
        x[ie] = -(A[ied] @ x + B[ied] @ u0) / A[ied, ie]


def gust_time(ac, cond):
    return ac.altitude / cond.speed


def matrices(kind, theta, ac, cond, outputs=OUTPUTS, gusts=False):
    """The continuous StateSpace (states rad, inputs rad, outputs in recorded units).

    theta: mapping of every AERO name to its value (seed units). Biases are not here.
    gusts: add the roll-gust state (filter error).
    """
    V = cond.speed
    qS = 0.5 * ac.rho * V * V * ac.area
    b2v = ac.span / (2.0 * V)
    n_base = n_states(kind, gusts)
    modes = mode_states(kind, theta, gusts)     # the structural modes' states go last
    flex, boom = "roll" in modes, "boom" in modes
    n = n_base + 2 * len(modes)
    lag = kind == "lag"
    ib, ip, ir, iphi = range(4)
    idr, ida = (4, 5) if lag else (None, None)
    ipg = n_base - 1 if gusts else None

    def coef(c):                   # row over states, row over inputs of one coefficient
        xs, us = np.zeros(n), np.zeros(len(INPUTS))
        xs[ib] = theta[f"{c}_beta"] * R
        xs[ip] = theta[f"{c}_p"] * b2v
        xs[ir] = theta[f"{c}_r"] * b2v
        if ipg is not None:
            xs[ipg] = -theta[f"{c}_p"] * b2v
        if lag:
            xs[idr] = theta[f"{c}_dr"] * R
            xs[ida] = theta[f"{c}_da"] * R
        else:
            us[0] = theta[f"{c}_dr"] * R
            us[1] = theta[f"{c}_da"] * R
        return xs, us

    A, B = np.zeros((n, n)), np.zeros((n, len(INPUTS)))
    cy, cl, cn = coef("Cy"), coef("Cl"), coef("Cn")
    ky, kl, kn = qS / (ac.mass * V), qS * ac.span / ac.Ix, qS * ac.span / ac.Iz
    A[ib] = ky * cy[0]
    B[ib] = ky * cy[1]
    A[ib, ip] += math.sin(cond.alpha0)
    A[ib, ir] -= math.cos(cond.alpha0)
    A[ib, iphi] += G0 / V * math.cos(cond.theta0)
    A[ib, ib] += G0 / V * math.sin(cond.gamma0)
    A[ip], B[ip] = kl * cl[0], kl * cl[1]
    A[ir], B[ir] = kn * cn[0], kn * cn[1]
    A[iphi, ip] = 1.0
    A[iphi, ir] = math.tan(cond.theta0)
    if ipg is not None:
        A[ipg, ipg] = -1.0 / gust_time(ac, cond)
    if lag:
        for i, j, name in ((idr, 0, "tau"), (ida, 1, "tau_a")):
            tau = max(theta[name], 1e-4)
            A[i, i] = -1.0 / tau
            B[i, j] = 1.0 / tau
    # constant terms (C.0) enter like an input held at 1
    e = np.zeros(n)
    e[ib], e[ip], e[ir] = ky * theta["Cy0"], kl * theta["Cl0"], kn * theta["Cn0"]
    if flex:                   # eta'' + 2 zeta w eta' + w^2 eta = w^2 p'
        ie, ied = modes["roll"]
        w = 2.0 * math.pi * ac.roll_mode_hz
        A[ie, ied] = 1.0
        A[ied] += w * w * A[ip]
        B[ied] += w * w * B[ip]
        e[ied] += w * w * e[ip]
        A[ied, ie] -= w * w
        A[ied, ied] -= 2.0 * theta["roll_mode_zeta"] * w
    if boom:                   # the same, driven by the fin's side-force coefficient
        ie, ied = modes["boom"]
        w = 2.0 * math.pi * ac.boom_mode_hz
        w2 = w * w
        A[ie, ied] = 1.0
        A[ied, ib] += w2 * theta["Cy_beta"] * R
        if lag:
            A[ied, idr] += w2 * theta["Cy_dr"] * R
        else:
            B[ied, 0] += w2 * theta["Cy_dr"] * R
        A[ied, ie] -= w2
        A[ied, ied] -= 2.0 * ac.boom_mode_zeta * w

    rows_C, rows_D, const = [], [], []
    for name in outputs:
        c, d, k = np.zeros(n), np.zeros(len(INPUTS)), 0.0
        if name == "beta":
            x_v = theta.get("vane_x")
            c[ib], c[ir] = R, R * (ac.vane_x if x_v is None else x_v) / V
        elif name == "p":
            c[ip] = R
            if flex:
                c[n_base + 1] = R * theta["roll_mode_gain"]
        elif name == "r":
            c[ir] = R
            if boom:
                c[modes["boom"][1]] = R * theta["boom_r_gain"]
        elif name == "ay":
            c = qS / ac.mass * cy[0] + ac.accel_x * A[ir] - ac.accel_z * A[ip]
            d = qS / ac.mass * cy[1] + ac.accel_x * B[ir] - ac.accel_z * B[ip]
            k = qS / ac.mass * theta["Cy0"] + ac.accel_x * e[ir] - ac.accel_z * e[ip]
            if boom:
                ied = modes["boom"][1]
                c = c + theta["boom_ay_gain"] * A[ied]
                d = d + theta["boom_ay_gain"] * B[ied]
        elif name == "tail_side":
            kt = qS * ac.tail_arm * R
            c[ib] = kt * theta["Cy_beta"]
            if lag:
                c[idr] = kt * theta["Cy_dr"]
            else:
                d[0] = kt * theta["Cy_dr"]
        else:
            raise ValueError(f"unknown output {name!r}")
        rows_C.append(c)
        rows_D.append(d)
        const.append(k)
    return StateSpace(A=A, B=B, e=e, C=np.array(rows_C), D=np.array(rows_D),
                      k=np.array(const))
