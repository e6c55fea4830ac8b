"""The seed's lateral-directional equations (pEst, Sec. III), rigid and with rudder lag.

Written from the seed's text, not from any simulator. The seed works in degrees with
R = 57.3 deg/rad: beta and rudder derivatives are per degree, rate derivatives per radian
of pb/2V (b/(2VR) times a rate in deg/s). Here the states are radians and SI and the
derivatives keep the seed's units, so R appears where a per-degree derivative meets a
radian. Linearised about wings-level flight at alpha0 on a flight path gamma0
(theta0 = alpha0 + gamma0); the inertia-coupling products qr, pq of the seed are second
order and drop:

    beta' = sin(a0) p - cos(a0) r + qS/(mV) Cy + g/V cos(th0) phi + g/V sin(g0) beta
    p'    = qSb Cl / Ix          r' = qSb Cn / Iz          phi' = p + tan(th0) r
    C.    = C.0 + C.beta R beta + b/2V (C.p p + C.r r) + C.dr R d + C.da R da
    lag:    x_lag' = (dr - x_lag) / tau,  d = x_lag   (rigid: d = dr)

Outputs, in the recorded units (the seed's z = [beta, p, r, a_y, tail side]):

    beta (degree)     R (beta + x_vane r / V)          vane x_vane ahead of the CG
    p, r (degree/s)   R p, R r
    ay (m s-2)        qS/m Cy + r' x_a - p' z_a + g bias_ay      (f + w' x r_a)
    tail_side (N m)   qS l R (Cy_dr d + Cy_beta beta) + bias     (the seed's equation)

plus each output's bias (`bias_<output>`; bias_ay in g as Table 6).
"""
from dataclasses import dataclass
import math

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter

from ...vocab import G0

R = 180.0 / math.pi
STATES = ("beta", "p", "r", "phi")
INPUTS = ("rudder", "aileron")
OUTPUTS = ("beta", "p", "r", "ay", "tail_side")
OUTPUT_UNITS = {"beta": "degree", "p": "degree/s", "r": "degree/s", "ay": "m s-2",
                "tail_side": "N m"}
BIAS_UNITS = {"beta": "degree", "p": "degree/s", "r": "degree/s", "ay": "g",
              "tail_side": "N m"}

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
    "Cl_da":   (0.0,       0.003),
    "Cn0":     (0.0,       0.0002),
    "Cn_beta": (0.00065,   0.0005),
    "Cn_p":    (0.0,       0.05),
    "Cn_r":    (-0.05,     0.05),
    "Cn_dr":   (-0.00095,  0.001),
    "Cn_da":   (0.0,       0.0015),
    "tau":     (0.3,       0.1),      # s; the seed's starting value
    # s: a first-order lag on the tail-side gauge alone (the boom bending between the
    # fin's load and the gauge; not in the seed's equations, estimated on request)
    "tail_lag": (0.0,      0.05),
    # m: where the sideslip vane effectively reads, ahead of the CG (prior: the
    # aircraft file's vane_x); estimable like a lag, since sidewash moves it too
    "vane_x":  (None,      2.0),      # vane booms are 0-3 m long
}
BIAS_TYPICAL = {"beta": 1.0, "p": 0.5, "r": 0.5, "ay": 0.01, "tail_side": 5.0}
INITIAL_TYPICAL = 1.0 / R          # rad: a degree, or a degree per second

# What each model estimates unless told otherwise: Table 6's list plus Cn_r (yaw damping
# carries a rudder doublet and QUADPAN gives no value) and the tail-side bias, less
# Cl_p (the seed's lag fit kept it at QUADPAN's -0.79: roll subsidence takes ~0.06 s,
# so a doublet sees only Cl_beta/Cl_p and Cl_r/Cl_p) and Cy0 (a side force at zero
# sideslip looks exactly like the accelerometer's bias plus a bank angle). The lag
# model also estimates the tail gauge's own lag (tail_lag): without it the boom's
# bending, which only the gauge sees, is read as aerodynamic lag (+0.01 s on tau).
# Both estimate where the sideslip vane effectively reads (vane_x): a vane's r x / V
# term is 1 deg at 5 deg/s, and its effective position (sidewash) is rarely known.
FREE = {
    "rigid": ("Cy_beta", "Cy_dr", "Cl0", "Cl_beta", "Cl_r", "Cn0",
              "Cn_beta", "Cn_r", "Cn_dr", "vane_x", "bias_ay", "bias_tail_side"),
    "lag": ("Cy_beta", "Cy_dr", "Cl0", "Cl_beta", "Cl_r", "Cn0", "Cn_beta", "Cn_r",
            "Cn_dr", "tau", "tail_lag", "vane_x", "bias_ay", "bias_tail_side"),
}
MODELS = tuple(FREE)


@dataclass(frozen=True)
class Aircraft:
    """Constants the equations need (seed Tables 1 and 3; installation geometry)."""
    span: float = 34.7              # b, m [seed T1]
    area: float = 31.0              # S, m^2 [seed T1]
    mass: float = 110.0             # kg gross [seed II]
    Ix: float = 3920.0              # kg m^2 with apparent mass (T3 prints 392: lost digit)
    Iz: float = 2910.0              # kg m^2 with apparent mass [seed T3]
    rho: float = 1.17               # kg/m^3, dawn at ~700 m (set it for the day)
    lift_to_drag: float = 36.0      # glide path gamma0 = -atan(1/(L/D)) [seed II]
    powered: bool = False           # level flight (gamma0 = 0) instead of a glide
    speed: float = 7.8              # m/s, used only when no airspeed channel is recorded
    alpha0_deg: float = 2.0         # used only when no alpha channel is recorded
    tail_arm: float = 2.5           # l: tail-side strain gauge to rudder hinge, m
    vane_x: float = 1.5             # sideslip vane ahead of the CG, m
    accel_x: float = -0.25          # lateral accelerometer position from the CG, m (body)
    accel_z: float = -0.35

    def replace(self, **kw):
        import dataclasses
        return dataclasses.replace(self, **kw)


@dataclass(frozen=True)
class Condition:
    """The flight condition one manoeuvre is linearised about."""
    speed: float                    # V, m/s
    alpha0: float                   # rad
    gamma0: float                   # rad

    @property
    def theta0(self):
        return self.alpha0 + self.gamma0


def condition(aircraft, speed=None, alpha0_deg=None):
    V = aircraft.speed if speed is None else float(speed)
    a0 = aircraft.alpha0_deg if alpha0_deg is None else float(alpha0_deg)
    gamma0 = 0.0 if aircraft.powered else -math.atan(1.0 / aircraft.lift_to_drag)
    return Condition(V, a0 / R, gamma0)


@dataclass(frozen=True)
class StateSpace:
    """x' = A x + B u + e,  y = C x + D u + k (continuous time; e, k the constant terms)."""
    A: np.ndarray
    B: np.ndarray
    e: np.ndarray
    C: np.ndarray
    D: np.ndarray
    k: np.ndarray


@dataclass(frozen=True)
class Discrete:
    """x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1] + ed,  y = C x + D u + k (first-order hold)."""
    Ad: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    ed: np.ndarray
    C: np.ndarray
    D: np.ndarray
    k: np.ndarray


def n_states(kind):
    return len(STATES) + (1 if kind == "lag" else 0)


def matrices(kind, theta, ac, cond, outputs=OUTPUTS):
    """The continuous StateSpace (states rad, inputs rad, outputs in recorded units).

    theta: mapping of every AERO name to its value (seed units). Biases are not here.
    """
    V = cond.speed
    qS = 0.5 * ac.rho * V * V * ac.area
    b2v = ac.span / (2.0 * V)
    n = n_states(kind)
    lag = kind == "lag"
    ib, ip, ir, iphi = range(4)
    idr = 4 if lag else None

    def coef(c):                   # row over states, row over inputs of one coefficient
        xs, us = np.zeros(n), np.zeros(len(INPUTS))
        xs[ib] = theta[f"{c}_beta"] * R
        xs[ip] = theta[f"{c}_p"] * b2v
        xs[ir] = theta[f"{c}_r"] * b2v
        if lag:
            xs[idr] = theta[f"{c}_dr"] * R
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
    if lag:
        tau = max(theta["tau"], 1e-4)
        A[idr, idr] = -1.0 / tau
        B[idr, 0] = 1.0 / tau
    # constant terms (C.0) enter like an input held at 1
    e = np.zeros(n)
    e[ib], e[ip], e[ir] = ky * theta["Cy0"], kl * theta["Cl0"], kn * theta["Cn0"]

    rows_C, rows_D, const = [], [], []
    for name in outputs:
        c, d, k = np.zeros(n), np.zeros(len(INPUTS)), 0.0
        if name == "beta":
            x_v = theta.get("vane_x")
            c[ib], c[ir] = R, R * (ac.vane_x if x_v is None else x_v) / V
        elif name == "p":
            c[ip] = R
        elif name == "r":
            c[ir] = R
        elif name == "ay":
            c = qS / ac.mass * cy[0] + ac.accel_x * A[ir] - ac.accel_z * A[ip]
            d = qS / ac.mass * cy[1] + ac.accel_x * B[ir] - ac.accel_z * B[ip]
            k = qS / ac.mass * theta["Cy0"] + ac.accel_x * e[ir] - ac.accel_z * e[ip]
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
    return StateSpace(A=A, B=B, e=e, C=np.array(rows_C), D=np.array(rows_D), k=np.array(const))


def with_output_filter(ss, lags):
    """ss with a first-order lag y_f' = (y - y_f)/T appended per output (T = lags[i];
    0: none), for outputs whose recording filter is not already in the input
    (see ESTIMATION.md)."""
    A, B, e, C, D, k = ss.A, ss.B, ss.e, ss.C, ss.D, ss.k
    lags = np.asarray(lags, float)
    sel = np.flatnonzero(lags > 0)
    if sel.size == 0:
        return ss
    n, m = A.shape[0], len(sel)
    A2 = np.zeros((n + m, n + m))
    A2[:n, :n] = A
    B2 = np.vstack([B, D[sel] / lags[sel, None]])
    e2 = np.concatenate([e, k[sel] / lags[sel]])
    for j, i in enumerate(sel):
        A2[n + j, :n] = C[i] / lags[i]
        A2[n + j, n + j] = -1.0 / lags[i]
    C2 = np.hstack([C, np.zeros((C.shape[0], m))])
    D2, k2 = D.copy(), k.copy()
    for j, i in enumerate(sel):
        C2[i] = 0.0
        C2[i, n + j] = 1.0
        D2[i] = 0.0
        k2[i] = 0.0
    return StateSpace(A=A2, B=B2, e=e2, C=C2, D=D2, k=k2)


def discretize(ss, dt):
    """The Discrete model of ss: exact for inputs linear between samples (first-order
    hold), the constant e held."""
    A = ss.A
    n, m = A.shape[0], ss.B.shape[1] + 1
    Bx = np.hstack([ss.B, ss.e[:, None]])
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A * dt
    M[:n, n:n + m] = Bx * dt
    M[n:n + m, n + m:] = np.eye(m)
    E = expm(M)
    Ad = E[:n, :n]
    G1 = E[:n, n:n + m]             # integral of the held part
    G2 = E[:n, n + m:]              # integral of the ramp part
    B1 = G2[:, :-1]
    B0 = G1[:, :-1] - B1
    ed = G1[:, -1]
    return Discrete(Ad=Ad, B0=B0, B1=B1, ed=ed, C=ss.C, D=ss.D, k=ss.k)


def simulate(dm, x0, u):
    """Outputs (n, ny) of the Discrete model dm for inputs u (n, nu) from state x0 at the
    first sample."""
    n = len(u)
    Ad = dm.Ad
    x = np.asarray(x0, float)
    drive = u[:-1] @ dm.B0.T + u[1:] @ dm.B1.T + dm.ed
    X = _modal_run(Ad, x, drive)
    if X is None:                         # (nearly) defective: the plain recursion
        X = np.empty((n, len(x0)))
        X[0] = x
        AdT = Ad.T
        for i in range(n - 1):
            x = x @ AdT + drive[i]
            X[i + 1] = x
    return X @ dm.C.T + u @ dm.D.T + dm.k


def _modal_run(Ad, x0, drive):
    """x[k+1] = Ad x[k] + drive[k] in modal coordinates, one first-order recursion per
    eigenvalue (scipy.signal.lfilter); None when the eigenvectors are ill-conditioned."""
    lam, V = np.linalg.eig(Ad)
    if np.linalg.cond(V) > 1e6:
        return None
    Vi = np.linalg.inv(V)
    z0 = Vi @ x0
    d = drive @ Vi.T
    Z = np.empty((len(drive) + 1, len(lam)), complex)
    Z[0] = z0
    for i, li in enumerate(lam):
        Z[1:, i] = lfilter([1.0], [1.0, -li], d[:, i], zi=[li * z0[i]])[0]
    return (Z @ V.T).real
