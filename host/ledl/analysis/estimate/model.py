"""What every estimation model shares: the aircraft's constants, the flight condition a
manoeuvre is linearised about, linear state-space models and their exact discretisation.

The models themselves are written from the seed's equations (lateral.py) and from the
textbook short period (longitudinal.py), never from a simulator's code. States are
radians and SI; outputs are in the units the flight file records.
"""
from dataclasses import dataclass, fields, replace
import math

import numpy as np
from scipy.linalg import expm

R = 180.0 / math.pi


@dataclass(frozen=True)
class Aircraft:
    """Constants the equations need (seed Tables 1 and 3; installation geometry)."""
    span: float = 34.7              # b, m [seed T1]
    area: float = 31.0              # S, m^2 [seed T1]
    mass: float = 110.0             # kg gross [seed II]
    Ix: float = 3920.0              # kg m^2 with apparent mass (T3 prints 392: lost digit)
    Iy: float = 340.0               # kg m^2 with apparent mass [seed T3]
    Iz: float = 2910.0              # kg m^2 with apparent mass [seed T3]
    # the air carried along in heave: "approximately twice the wing weight" (22.3 kg)
    # [seed II, T1]; it divides the normal force (the seed: include it consistently)
    heave_apparent_mass: float = 44.6
    rho: float = 1.17               # kg/m^3, dawn at ~700 m (set it for the day)
    lift_to_drag: float = 36.0      # glide path gamma0 = -atan(1/(L/D)) [seed II]
    powered: bool = False           # level flight (gamma0 = 0) instead of a glide
    speed: float = 7.8              # m/s, used only when no airspeed channel is recorded
    alpha0_deg: float = 2.0         # used only when no alpha channel is recorded
    # the flight's height: the vertical gusts' scale L_w (MIL-F-8785C at low altitude:
    # L_w = h), so the roll and vertical gusts stay correlated for h / V seconds
    # [seed III: "typically flies at 3-4 m"]
    altitude: float = 3.5
    # d(downwash)/d(alpha) at the tail: splits the pitch damping a short period sees
    # (Cm_q + Cm_alphadot) into its two parts, Cm_alphadot = eps Cm_q; lifting line for
    # the seed's aspect ratio, 2 CL_alpha / (pi A) = 2 x 6 / (pi 39.4) ~ 0.1
    downwash_gradient: float = 0.1
    # the first wing bending modes the roll gyro's and the normal accelerometer's mounts
    # ride (seed Table 4: mode 9 asymmetric, mode 7 symmetric), Hz
    roll_mode_hz: float = 0.879
    heave_mode_hz: float = 0.559
    # the tail boom's first side bending (Table 4, mode 11), which the yaw gyro and the
    # side accelerometer ride, and its damping ("20 % of critical" [seed III])
    boom_mode_hz: float = 1.183
    boom_mode_zeta: float = 0.2
    tail_arm: float = 2.5           # l: tail-side strain gauge to rudder hinge, m
    vane_x: float = 1.5             # sideslip vane ahead of the CG, m
    alpha_vane_x: float = 1.5       # angle-of-attack vane ahead of the CG, m
    accel_x: float = -0.25          # accelerometer position from the CG, m (body axes)
    accel_z: float = -0.35

    def replace(self, **kw):
        return replace(self, **kw)

    def problems(self):
        """What makes these constants unusable (non-finite, or a mass, inertia, density,
        size or speed that is not positive), as short phrases; empty when all is well."""
        out = []
        positive = ("span", "area", "mass", "Ix", "Iy", "Iz", "rho", "lift_to_drag",
                    "speed", "altitude", "roll_mode_hz", "heave_mode_hz", "boom_mode_hz",
                    "boom_mode_zeta")
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool):
                continue
            if not math.isfinite(v):
                out.append(f"{f.name} = {v} is not a number")
            elif f.name in positive and v <= 0:
                out.append(f"{f.name} = {v:g} must be positive")
            elif f.name in ("heave_apparent_mass", "downwash_gradient") and v < 0:
                out.append(f"{f.name} = {v:g} must not be negative")
        return out

    @property
    def chord(self):
        return self.area / self.span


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
    drive = u[:-1] @ dm.B0.T + u[1:] @ dm.B1.T + dm.ed
    return run_states(dm.Ad, x0, drive) @ dm.C.T + u @ dm.D.T + dm.k


def run_states(Ad, x0, drive):
    """States (n, nx) of x[k+1] = Ad x[k] + drive[k] from x[0] = x0 (drive: (n-1, nx))."""
    x = np.asarray(x0, float)
    X = _modal_run(Ad, x, drive)
    if X is None:                         # (nearly) defective: the plain recursion
        X = np.empty((len(drive) + 1, len(x)))
        X[0] = x
        AdT = Ad.T
        for i in range(len(drive)):
            x = x @ AdT + drive[i]
            X[i + 1] = x
    return X


def _modal_run(Ad, x0, drive):
    """x[k+1] = Ad x[k] + drive[k] in modal coordinates, one first-order recursion per
    eigenvalue (scipy.signal.lfilter); None when the eigenvectors are ill-conditioned.
    scipy.signal is imported here, not with the module: it costs ~1.3 s, and reading a
    saved estimate (the campaign's scan, the debrief) needs the package, not a fit."""
    from scipy.signal import lfilter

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
