"""Filter-error estimation: maximum likelihood with process noise; nothing about aircraft.

    fit(problem) -> FemFit

Each segment's linear model (a `model.Discrete`, its initial state and output biases)
is given for a parameter vector theta. Process noise of intensity q_j drives the states
named by the segment's `noise` matrix (Gamma, n x nq); measurement noise has one
variance Rm_i per output. A steady-state Kalman filter predicts every sample from the
ones before it (Maine & Iliff, NASA RP-1168; Jategaonkar, Flight Vehicle System
Identification, ch. 5):

    x~[k+1] = Ad x^[k] + B0 u[k] + B1 u[k+1] + ed        (prediction)
    x^[k]   = x~[k] + K e[k],   e[k] = z[k] - C x~[k] - D u[k] - k - bias
    P = Ad P Ad' - Ad P C' S^-1 C P Ad' + Qd,  S = C P C' + diag(Rm),  K = P C' S^-1
    Qd = dt/2 (G q G' + Ad G q G' Ad')           (trapezoidal rule for the noise integral)

and the negative log-likelihood of the innovations e is

    L = sum over segments of  1/2 sum_k e' S^-1 e + N/2 ln det S.

theta, q and ln Rm are estimated together by Fisher scoring (Gauss-Newton for a Gaussian
likelihood whose covariance depends on the parameters) with Levenberg damping; the
sensitivities are central differences (one-sided and exact for the parameters that
enter one segment linearly: initial states and biases). Rm > 0 keeps the filter gain
valid (K C has no eigenvalue above one) without a separate constraint. With q = 0 the
filter never corrects (K = 0) and this is output error with R = Rm.

Bounds: the Cramer-Rao bound from the innovations' information matrix, and the same
corrected for whatever colour the innovations keep (Morelli & Klein, as oe.py): a
model that misses dynamics (structural modes, gusts with their own correlation) leaves
coloured innovations and would otherwise be over-confident.
"""
from dataclasses import dataclass
import math

import numpy as np
from threadpoolctl import threadpool_limits

from . import model as m
from .oe import coloured_bracket

LOG_STEP = 1e-3             # central-difference step of ln q and ln Rm
# ln q is kept within this range of the typical intensities: at the bottom the noise is
# negligible (the fit is output error's), the top is turbulence no glider flies in
Q_RANGE = (1e-6, 1e4)
# Rm is kept above this share of the output's white-noise level (half the mean square
# of its first differences): a filter allowed to trust a sensor completely reads every
# pickup the model lacks as dynamics. At 1e-3 the beta vane's and the accelerometer's
# Rm sat on it at three times the default turbulence, and the bounds were too small
# (every derivative covered on 2 of 5 seeds; at 0.1 and 0.3: 4 of 5; docs/ESTIMATION.md)
RM_FLOOR = 0.1
SDA_ITERATIONS = 60         # doubling steps (quadratic convergence: ~10 needed)
# converged: the last step changed ln L by < tol_nll and a full (undamped) scoring step
# would gain less than this more (a tenth of the 0.5 one bound is worth)
GAIN_LEFT = 0.05


@dataclass
class System:
    """One segment's model at a parameter vector."""
    dm: m.Discrete
    x0: np.ndarray
    bias: np.ndarray             # (ny,) added to the outputs
    noise: np.ndarray            # Gamma (n, nq): state rows each noise intensity drives


@dataclass
class Problem:
    names: list                  # model parameters (theta)
    theta0: np.ndarray
    scale: np.ndarray            # typical sizes
    lower: np.ndarray
    upper: np.ndarray
    owner: np.ndarray            # per parameter: -1 shared, i: segment i only
    linear: np.ndarray           # per parameter: enters its segment's outputs linearly
    systems: object              # (theta, segments or None) -> [System]
    data: list                   # [(u (n, nu), z (n, ny))] per segment
    outputs: list
    noise_names: list            # nq
    q0: np.ndarray               # starting noise intensities
    q_scale: np.ndarray          # their typical sizes
    rm0: np.ndarray              # starting measurement-noise variances (ny)
    dts: list                    # sample interval per segment, s
    # the outputs' white-noise levels (ny), which RM_FLOOR refers to (None: rm0); a fit
    # warm-started from another's Rm keeps the same floor
    rm_white: np.ndarray = None


@dataclass
class FemFit:
    names: list                  # theta names, then q names, then Rm names
    theta: np.ndarray            # all of them (q as intensities, Rm as variances)
    cr: np.ndarray
    cr_corrected: np.ndarray
    correlation: np.ndarray
    S: list                      # innovation covariance per segment
    rm: np.ndarray
    q: np.ndarray
    neg_log_likelihood: float
    iterations: int
    evaluations: int
    converged: bool
    reason: str
    residuals: list              # innovations per segment
    predictions: list            # one-step predicted outputs per segment


def riccati(Ad, C, Qd, rm):
    """The a-priori steady-state covariance P of the Kalman filter, by the structure-
    preserving doubling algorithm (a few small products: far cheaper here than a QZ)."""
    n = Ad.shape[0]
    if not np.any(Qd):
        return np.zeros((n, n))
    A, G, H = Ad.T.copy(), C.T @ (C / rm[:, None]), Qd.copy()
    eye = np.eye(n)
    for _ in range(SDA_ITERATIONS):
        Wi = np.linalg.inv(eye + G @ H)
        AW = A @ Wi
        H_new = H + A.T @ H @ Wi @ A
        G = G + AW @ G @ A.T
        A = AW @ A
        done = np.max(np.abs(H_new - H)) <= 1e-12 * max(float(np.max(np.abs(H_new))), 1e-300)
        H = H_new
        if done:
            break
    return 0.5 * (H + H.T)


def gain(system, q, rm, dt):
    """(K, S) of the steady-state filter."""
    dm = system.dm
    Gq = system.noise * q[None, :]
    Qc = Gq @ system.noise.T
    Qd = 0.5 * dt * (Qc + dm.Ad @ Qc @ dm.Ad.T)
    P = riccati(dm.Ad, dm.C, Qd, rm)
    S = dm.C @ P @ dm.C.T + np.diag(rm)
    S = 0.5 * (S + S.T)
    return P @ dm.C.T @ np.linalg.inv(S), S


def innovations(system, K, u, z):
    """(innovations, one-step predicted outputs) of the filter with gain K."""
    dm = system.dm
    AK = dm.Ad @ K
    Af = dm.Ad - AK @ dm.C
    out_const = u @ dm.D.T + dm.k + system.bias
    drive = (z[:-1] - out_const[:-1]) @ AK.T + u[:-1] @ dm.B0.T + u[1:] @ dm.B1.T + dm.ed
    X = m.run_states(Af, system.x0, drive)
    y = X @ dm.C.T + out_const
    return z - y, y


class _Evaluator:
    """Innovations and covariances for (theta, q, Rm), reusing what a change of the noise
    or of a linear parameter does not touch."""

    def __init__(self, p, dt):
        self.p, self.dt, self.count = p, dt, 0

    def systems(self, theta, which=None):
        return self.p.systems(theta, which)

    def run(self, systems, q, rm, which):
        out = []
        for s, i in zip(systems, which):
            K, S = gain(s, q, rm, self.dt[i])
            e, y = innovations(s, K, *self.p.data[i])
            out.append((e, S, K, y))
            self.count += 1
        return out


def _nll(runs):
    total = 0.0
    for e, S, _, _ in runs:
        Si = np.linalg.inv(S)
        total += 0.5 * float(np.einsum("ti,ij,tj->", e, Si, e)) \
            + 0.5 * len(e) * float(np.linalg.slogdet(S)[1])
    return total


def _split(p, phi):
    nt, nq = len(p.theta0), len(p.q0)
    return phi[:nt], np.exp(phi[nt:nt + nq]), np.exp(phi[nt + nq:])


def _derivatives(ev, p, phi, steps, lo, central=True):
    """Per segment: base run, d e / d phi (n, ny, np) and d S / d phi (ny, ny, np).
    Central differences (forward ones where the step would cross a lower bound, or all
    of them with central=False: the iterations need a direction, the bounds more)."""
    theta, q, rm = _split(p, phi)
    nseg = len(p.data)
    allseg = list(range(nseg))
    base_sys = ev.systems(theta)
    base = ev.run(base_sys, q, rm, allseg)
    n_p = len(phi)
    de = [np.zeros(b[0].shape + (n_p,)) for b in base]
    dS = [np.zeros(b[1].shape + (n_p,)) for b in base]
    nt = len(p.theta0)
    for j in range(n_p):
        h = steps[j]
        if j < nt and p.linear[j]:                  # one segment, linear: one step, exact
            i = int(p.owner[j])
            tp = theta.copy()
            tp[j] += h
            s = ev.systems(tp, [i])[0]
            e, _ = innovations(s, base[i][2], *p.data[i])
            ev.count += 1
            de[i][..., j] = (e - base[i][0]) / h
            continue
        which = allseg if j >= nt or p.owner[j] < 0 else [int(p.owner[j])]
        signs = (1.0, -1.0) if central and phi[j] - h >= lo[j] else (1.0,)
        runs = []
        for sign in signs:
            ph = phi.copy()
            ph[j] += sign * h
            t2, q2, r2 = _split(p, ph)
            sys2 = ev.systems(t2, which) if j < nt else [base_sys[i] for i in which]
            runs.append(ev.run(sys2, q2, r2, which))
        if len(signs) == 1:
            runs.append([base[i] for i in which])
        span = h * len(signs)
        for i, rp, rmn in zip(which, *runs):
            de[i][..., j] = (rp[0] - rmn[0]) / span
            dS[i][..., j] = (rp[1] - rmn[1]) / span
    return base, de, dS


def _score(base, de, dS):
    n_p = de[0].shape[-1]
    g, M = np.zeros(n_p), np.zeros((n_p, n_p))
    Me = np.zeros((n_p, n_p))
    for (e, S, _, _), d, s in zip(base, de, dS):
        N = len(e)
        Si = np.linalg.inv(S)
        Shat = e.T @ e / N
        Jw = np.einsum("ij,tjp->tip", Si, d)
        g += np.einsum("ti,tip->p", e, Jw)
        Me += np.einsum("tip,tiq->pq", d, Jw)
        A = np.einsum("ij,jkp->ikp", Si, s)             # S^-1 dS_p
        g += 0.5 * N * np.einsum("iip->p", A - np.einsum("ijp,jk->ikp", A, Si @ Shat))
        M += 0.5 * N * np.einsum("ijp,jiq->pq", A, A)
    return g, Me + M, Me


def fit(problem, **kw):
    """Fisher scoring from problem's start; FemFit. Trial steps that overflow (a noise
    intensity far off) are simply rejected, so numpy's warnings about them are not
    shown."""
    with threadpool_limits(limits=1), np.errstate(over="ignore", invalid="ignore",
                                                  divide="ignore"):
        return _fit(problem, **kw)


def _fit(p, max_iter=40, tol_nll=0.01, tol_step=1e-4, min_lag=None):
    nq, ny = len(p.q0), len(p.outputs)
    ev = _Evaluator(p, p.dts)
    phi = np.concatenate([p.theta0, np.log(p.q0), np.log(p.rm0)])
    scale = np.concatenate([p.scale, np.ones(nq + ny)])
    white = p.rm0 if p.rm_white is None else p.rm_white
    lo = np.concatenate([p.lower, np.log(Q_RANGE[0] * p.q_scale), np.log(RM_FLOOR * white)])
    hi = np.concatenate([p.upper, np.log(Q_RANGE[1] * p.q_scale), np.full(ny, np.inf)])
    steps = np.concatenate([1e-3 * p.scale, np.full(nq + ny, LOG_STEP)])
    lam, converged, reason, k = 1e-3, False, "iteration limit", 0
    base, de, dS = _derivatives(ev, p, phi, steps, lo, central=False)
    nll = _nll(base)
    drop = math.inf
    for k in range(1, max_iter + 1):
        g, M, _ = _score(base, de, dS)
        Ms = M * scale[:, None] * scale[None, :]
        gs = g * scale
        # what a full scoring step would still gain: a small last change with a large
        # damping is no sign of the optimum (the fit stopped 100-200 in ln L short)
        full = _bounded_step(Ms, gs, 1e-6, phi, lo, hi, scale)
        gain_left = math.inf if full is None else -float(gs @ full) / 2
        if drop < tol_nll and gain_left < GAIN_LEFT:
            converged, reason = True, "likelihood change"
            k -= 1
            break
        improved = False
        for _ in range(12):
            dx = _bounded_step(Ms, gs, lam, phi, lo, hi, scale)
            if dx is None:
                lam *= 10
                continue
            trial = np.clip(phi + dx * scale, lo, hi)
            t, q, rm = _split(p, trial)
            try:
                trial_nll = _nll(ev.run(ev.systems(t), q, rm, list(range(len(p.data)))))
            except (np.linalg.LinAlgError, FloatingPointError, ValueError):
                trial_nll = math.inf      # a filter that diverges: not a step to take
            if np.isfinite(trial_nll) and trial_nll <= nll:
                improved = True
                break
            lam *= 10
        if not improved:
            reason = "no step lowers the likelihood further"
            converged = True
            break
        step = float(np.max(np.abs((trial - phi) / scale)))
        drop = nll - trial_nll
        phi, nll = trial, trial_nll
        lam = max(lam / 10, 1e-6)
        # a change of 0.01 in ln L is far below the 0.5 one standard deviation of any
        # parameter is worth: the tail of a slow (linear) convergence is not waited for,
        # once a full step would gain little more either (checked at the loop's top)
        if step < tol_step:
            converged, reason = True, "step size"
            break
        base, de, dS = _derivatives(ev, p, phi, steps, lo, central=False)
    base, de, dS = _derivatives(ev, p, phi, steps, lo)
    g, M, Me = _score(base, de, dS)
    cr, crc, corr = _bounds(p, base, de, M, Me, scale, min_lag)
    theta, q, rm = _split(p, phi)
    names = list(p.names) + [f"q_{n}" for n in p.noise_names] + \
        [f"Rm_{o}" for o in p.outputs]
    values = np.concatenate([theta, q, rm])
    return FemFit(names=names, theta=values, cr=cr, cr_corrected=crc, correlation=corr,
                  S=[b[1] for b in base], rm=rm, q=q, neg_log_likelihood=float(nll),
                  iterations=k, evaluations=ev.count, converged=converged,
                  reason=f"{reason} after {k} scoring iteration(s)",
                  residuals=[b[0] for b in base], predictions=[b[3] for b in base])


def _bounded_step(Ms, gs, lam, phi, lo, hi, scale):
    """The damped scoring step (scaled units) with the parameters that sit on a bound
    and would be pushed through it held there (an active set), or None."""
    free = np.ones(len(gs), bool)
    for _ in range(len(gs)):
        A = Ms[np.ix_(free, free)]
        A = A + lam * np.diag(np.maximum(np.diag(A), 1e-12))
        try:
            d = -np.linalg.solve(A, gs[free])
        except np.linalg.LinAlgError:
            return None
        dx = np.zeros(len(gs))
        dx[free] = d
        tol = 1e-9 * scale
        out = ((phi <= lo + tol) & (dx < 0)) | ((phi >= hi - tol) & (dx > 0))
        if not out.any():
            return dx
        free &= ~out
    return np.zeros(len(gs))


def _bounds(p, base, de, M, Me, scale, min_lag):
    """Plain bounds from the full information matrix; corrected ones (theta only) with
    the innovations whitened by each segment's S."""
    S_ = np.diag(scale)
    lam, V = np.linalg.eigh(S_ @ M @ S_)
    lam = np.maximum(lam, 1e-14 * max(float(lam.max()), 1e-300))
    cov = S_ @ ((V / lam) @ V.T) @ S_
    cr = np.sqrt(np.maximum(np.diag(cov), 0.0))
    d = np.sqrt(np.maximum(np.diag(cov), 1e-300))
    corr = cov / d[:, None] / d[None, :]
    white_e, white_J = [], []
    for (e, S, _, _), dd in zip(base, de):
        L = np.linalg.cholesky(S)
        Li = np.linalg.inv(L)
        white_e.append(e @ Li.T)
        white_J.append(-np.einsum("ij,tjp->tip", Li, dd))
    B = coloured_bracket(white_e, white_J, np.ones(len(p.outputs)), min_lag=min_lag)
    lam, V = np.linalg.eigh(S_ @ Me @ S_)
    lam = np.maximum(lam, 1e-14 * max(float(lam.max()), 1e-300))
    Mi = (V / lam) @ V.T
    cov_c = S_ @ (Mi @ (S_ @ B @ S_) @ Mi) @ S_
    crc = np.sqrt(np.maximum(np.diag(cov_c), 0.0))
    seen = np.sqrt(np.maximum(np.diag(Me), 0)) * scale
    blind = ~(seen > 1e-10 * max(float(seen.max()), 1e-300))
    nt = len(p.theta0)
    blind[nt:] = False
    cr[blind] = crc[blind] = np.inf
    return cr, crc, corr
