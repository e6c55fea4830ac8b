"""Output-error estimation: knows residuals and sensitivities, nothing about aircraft.

    fit(problem) -> Fit

The problem gives, for a physical parameter vector theta, the residuals z - y(theta) of
every segment (n_i samples x n_y outputs) and their sensitivities d(residual)/d(theta)
(n_i x n_y x n_p). Parameters are scaled to order one (theta = theta0 + scale * x) for
scipy.optimize.least_squares, whose finite-difference steps and trust region assume
that (REFERENCE.md section 8). The measurement-noise covariance R (diagonal, one
variance per output) is estimated by relaxation (Jategaonkar): fit with R fixed, R from
the residuals, again, until R and the cost settle.

Bounds: the Cramer-Rao bound from the information matrix M = sum J' R^-1 J, and the
bound corrected for coloured residuals (Morelli & Klein 1995):
    Cov = M^-1 [ sum_i sum_j J_i' R^-1/2 Ree(i-j) R^-1/2 J_j ] M^-1
with Ree the residuals' auto- and cross-correlation within each segment (the biased
estimate under a Bartlett window of max_lag samples, which keeps the bracket positive
semi-definite; Grauer & Morelli 2016: a few lags suffice; all lags of a short record
are noisy, see docs/ESTIMATION.md for the measured choice), plus what quantities held
fixed but known only to within some sigma would move ("consider" parameters: the
controls' timing).
"""
from dataclasses import dataclass, field
import math

import numpy as np
from scipy.linalg import toeplitz
from scipy.optimize import least_squares
from threadpoolctl import threadpool_limits

SETTLED = 0.1                 # of a bound: a relaxation that moves no parameter more is done
STATUS = {0: "iteration limit", 1: "gradient", 2: "cost change", 3: "step size",
          4: "step size and cost change"}


@dataclass
class Problem:
    names: list                  # parameter names, in vector order
    theta0: np.ndarray           # starting values (physical units)
    scale: np.ndarray            # typical sizes: theta = theta0 + scale * x
    residuals: object            # theta -> [ (n_i, n_y) ]
    sensitivities: object        # theta -> [ (n_i, n_y, n_p) ] of the residuals
    outputs: list                # output names (n_y)
    lower: np.ndarray = None     # physical bounds (or None)
    upper: np.ndarray = None
    # cheaper sensitivities for the iterations (forward differences: they need only a
    # direction); None: `sensitivities` throughout. The bounds always use those.
    rough_sensitivities: object = None
    # quantities held fixed but known only to within sigma ("consider" parameters): a
    # list of (name, sigma, theta -> [(n_i, n_y)] d(residual)/d(quantity)); the
    # parameters each would move go into the corrected bounds
    consider: list = field(default_factory=list)


@dataclass
class Fit:
    names: list
    theta: np.ndarray
    cr: np.ndarray               # plain Cramer-Rao bounds, 1 sigma
    cr_corrected: np.ndarray     # corrected for coloured residuals, 1 sigma
    correlation: np.ndarray      # from the information matrix
    R: np.ndarray                # residual variance per output
    rms: np.ndarray              # residual rms per output
    cost: float                  # ML cost: 1/2 mean of weighted squared residuals
    relaxations: int
    evaluations: int
    converged: bool
    reason: str
    unidentified: list = field(default_factory=list)   # names, bound > typical size
    residuals: list = field(default_factory=list)

    def high_correlations(self, limit=0.9):
        out = []
        n = len(self.names)
        for i in range(n):
            for j in range(i + 1, n):
                c = self.correlation[i, j]
                if abs(c) > limit:
                    out.append((self.names[i], self.names[j], float(c)))
        return sorted(out, key=lambda x: -abs(x[2]))


def _stack_weighted(parts, w):
    return np.concatenate([(p * w).ravel() for p in parts])


def _stack_jac(parts, w, scale):
    rows = [(p * w[None, :, None]).reshape(-1, p.shape[-1]) for p in parts]
    return np.vstack(rows) * scale[None, :]


def _variances(res):
    allr = np.vstack(res)
    v = np.mean(allr ** 2, axis=0)
    return np.maximum(v, 1e-12 * max(float(v.max()), 1e-30))


def information(sens, R):
    """M = sum J' R^-1 J (physical units)."""
    w = 1.0 / np.sqrt(R)
    Js = np.vstack([(s * w[None, :, None]).reshape(-1, s.shape[-1]) for s in sens])
    return Js.T @ Js


def bandwidth(e, min_lag, factor=3.0):
    """Lags to keep for residuals e (n, ny): `factor` integral correlation times of the
    most coloured output (its autocorrelation summed up to the first zero crossing),
    at least min_lag, at most n - 1."""
    n = len(e)
    F = np.fft.rfft(e - e.mean(axis=0), 2 * n, axis=0)
    acf = np.fft.irfft(np.abs(F) ** 2, 2 * n, axis=0)[:n]
    acf = acf / np.maximum(acf[0], 1e-300)
    longest = 1.0
    for j in range(e.shape[1]):
        neg = np.flatnonzero(acf[:, j] <= 0)
        k0 = neg[0] if neg.size else n
        longest = max(longest, float(np.sum(acf[:k0, j])))
    return int(min(n - 1, max(min_lag, np.ceil(factor * longest))))


def coloured_bracket(res, sens, R, max_lag=None, min_lag=None):
    """sum_i sum_j J_i' W Ree(i-j) W J_j over segments, W = R^-1/2 (Morelli & Klein).

    max_lag: lags beyond it are left out, those inside weighted by the Bartlett window
    1 - k/(max_lag + 1) (which keeps the bracket positive semi-definite); None: all.
    min_lag: choose the window per segment from its residuals instead (`bandwidth`)."""
    w = 1.0 / np.sqrt(R)
    n_p = sens[0].shape[-1]
    out = np.zeros((n_p, n_p))
    for e, s in zip(res, sens):
        e = e * w
        J = s * w[None, :, None]
        n, ny = e.shape
        lag = bandwidth(e, min_lag) if min_lag is not None else max_lag
        # c[o, q, k] = (1/n) sum_t e[t+k, o] e[t, q]
        F = np.fft.rfft(e, 2 * n, axis=0)
        c = np.empty((ny, ny, n))
        for o in range(ny):
            for q in range(ny):
                c[o, q] = np.fft.irfft(F[:, o] * np.conj(F[:, q]), 2 * n)[:n] / n
        if lag is not None and lag < n:
            wk = np.clip(1.0 - np.arange(n) / (lag + 1.0), 0.0, 1.0)
            c *= wk[None, None, :]
        for o in range(ny):
            for q in range(ny):
                T = toeplitz(c[o, q], c[q, o])     # T[i, j] = E[e_i,o e_j,q]
                out += J[:, o, :].T @ (T @ J[:, q, :])
    return 0.5 * (out + out.T)


def considered(consider, theta, sens, R, cov):
    """Covariance the considered quantities add: each moves the estimate by
    d theta = -M^-1 J' R^-1 d(residual) per unit (the fit absorbs what it cannot
    model), times its sigma."""
    out = np.zeros_like(cov)
    w = 1.0 / R
    for _, sigma, dres in consider:
        g = sum(np.einsum("tip,i,ti->p", s, w, d) for s, d in zip(sens, dres(theta)))
        shift = -cov @ g * sigma
        out += np.outer(shift, shift)
    return out


def _bounds(M, bracket, scale):
    """Plain and corrected covariance in physical units, computed in scaled units."""
    S = np.diag(scale)
    Mz = S @ M @ S
    Bz = S @ bracket @ S
    lam, V = np.linalg.eigh(0.5 * (Mz + Mz.T))
    # a direction the data do not see gets a huge (not a zero) variance
    lam = np.maximum(lam, 1e-14 * max(float(lam.max()), 1e-300))
    Mi = (V / lam) @ V.T
    Cz = Mi @ Bz @ Mi
    return S @ Mi @ S, S @ Cz @ S, Mi


def fit(problem, **kw):
    """Relaxation + least_squares. Returns Fit (see the module docstring).

    Small matrices: BLAS threads only cost time here (100x on a loaded 2-core machine).
    """
    with threadpool_limits(limits=1):
        return _fit(problem, **kw)


def _fit(problem, max_relax=30, tol_cost=1e-4, tol_R=1e-3, max_nfev=200,
         unidentified_ratio=1.0, max_lag=None, min_lag=None, inner_tol=1e-6):
    p = problem
    scale = np.asarray(p.scale, float)
    theta = np.asarray(p.theta0, float).copy()
    lo = -np.inf * np.ones_like(theta) if p.lower is None else np.asarray(p.lower, float)
    hi = np.inf * np.ones_like(theta) if p.upper is None else np.asarray(p.upper, float)
    R = _variances(p.residuals(theta))
    rough = p.rough_sensitivities or p.sensitivities
    evaluations = 0
    cost_prev = None
    reason, converged, k = "not started", False, 0
    theta_prev = theta.copy()
    for k in range(1, max_relax + 1):
        w = 1.0 / np.sqrt(R)
        base = theta.copy()
        theta_prev = base

        def f(x):
            return _stack_weighted(p.residuals(base + scale * x), w)

        def jac(x):
            return _stack_jac(rough(base + scale * x), w, scale)

        x_lo, x_hi = (lo - base) / scale, (hi - base) / scale
        x0 = np.clip(np.zeros_like(theta), x_lo + 1e-12, x_hi - 1e-12)
        sol = least_squares(f, x0, jac=jac, bounds=(x_lo, x_hi), method="trf",
                            x_scale=1.0, ftol=inner_tol, xtol=inner_tol, gtol=1e-8,
                            max_nfev=max_nfev)
        evaluations += sol.nfev + (sol.njev or 0)
        theta = base + scale * sol.x
        res = p.residuals(theta)
        R_new = _variances(res)
        cost = 0.5 * np.mean(np.vstack(res) ** 2 / R_new)
        dR = float(np.max(np.abs(R_new - R) / R))
        dcost = math.inf if cost_prev is None else abs(cost - cost_prev) / max(cost, 1e-30)
        R, cost_prev = R_new, cost
        reason = STATUS.get(sol.status, sol.message)
        if dR < tol_R or (dcost < tol_cost and dR < 10 * tol_R):
            converged = sol.status > 0
            break
    res = p.residuals(theta)
    sens = p.sensitivities(theta)
    M = information(sens, R)
    B = coloured_bracket(res, sens, R, max_lag, min_lag)
    cov, cov_c, Mi = _bounds(M, B, scale)
    cov_c = cov_c + considered(p.consider, theta, sens, R, cov)
    cr = np.sqrt(np.maximum(np.diag(cov), 0.0))
    crc = np.sqrt(np.maximum(np.diag(cov_c), 0.0))
    seen = np.sqrt(np.diag(M)) * scale                 # a column the data never move
    blind = ~(seen > 1e-10 * max(float(seen.max()), 1e-300))
    cr[blind] = crc[blind] = np.inf
    d = np.sqrt(np.maximum(np.diag(Mi), 1e-300))
    corr = Mi / d[:, None] / d[None, :]
    ratio = np.maximum(cr, crc) / scale
    order = np.argsort(-ratio)
    unidentified = [p.names[i] for i in order
                    if not np.isfinite(ratio[i]) or ratio[i] > unidentified_ratio]
    allr = np.vstack(res)
    step = np.abs(theta - theta_prev) / np.maximum(np.maximum(cr, crc), 1e-300)
    settled = "R settled after" if converged else "stopped after"
    if not converged and sol.status > 0 and np.all(step[np.isfinite(step)] < SETTLED):
        # R still drifts (a model that misses part of the response), but the last
        # relaxation moved no parameter by a tenth of its bound: nothing left to gain
        converged = True
        settled = f"parameters moved < {SETTLED} of their bounds in the last of"
    return Fit(names=list(p.names), theta=theta, cr=cr, cr_corrected=crc, correlation=corr,
               R=R, rms=np.sqrt(np.mean(allr ** 2, axis=0)), cost=float(cost_prev),
               relaxations=k, evaluations=evaluations, converged=converged,
               reason=f"{reason}; {settled} {k} relaxation(s)", unidentified=unidentified,
               residuals=res)
