"""Levenberg-Marquardt least squares within box bounds, for the transfer-function fits.

scipy.optimize.least_squares does this job too (and a test checks that both reach the
same minimum), but importing scipy.optimize and the scipy.linalg it pulls in costs
~0.7 s of CPU, a quarter of the debrief pack's budget, for fits of <= 12 parameters
that converge in 10-40 steps. This is Marquardt's method with his scaling (the damping
multiplies the diagonal of J^T J, as least_squares' x_scale="jac"), a step clipped to
the bounds (a parameter the descent pushes against its bound is held there) and
least_squares' stopping rules (ftol, xtol).
"""
from typing import NamedTuple

import numpy as np

FTOL = 1e-8              # stop when a step lowers the cost by less than this share
XTOL = 1e-8              # ... or moves x by less than this, relative to |x|
DAMPING_START = 1e-3     # Marquardt's lambda, relative to the scaled curvature
DAMPING_UP, DAMPING_DOWN = 4.0, 3.0
DAMPING_MAX = 1e12       # a step this damped is no step: at a minimum (or a bound)


class Solution(NamedTuple):
    x: np.ndarray
    fun: np.ndarray          # the residuals at x
    nfev: int


def minimise(fun, jac, x0, lower, upper, max_nfev=200):
    """x within [lower, upper] of least sum(fun(x)**2), from x0 (clipped into the box);
    jac(x) is d fun / d x (residuals by parameters)."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    x = np.clip(np.asarray(x0, float), lower, upper)
    r = fun(x)
    cost, nfev = float(r @ r), 1
    J = jac(x)
    damping = DAMPING_START
    while nfev < max_nfev and np.isfinite(cost):
        g = J.T @ r
        # a parameter held at its bound by the descent direction is left out of the step
        free = ~(((x <= lower) & (g > 0)) | ((x >= upper) & (g < 0)))
        Jf = J[:, free]
        A, g = Jf.T @ Jf, g[free]
        scale = np.sqrt(np.maximum(np.diag(A), 1e-300))
        A_hat, g_hat = A / np.outer(scale, scale), g / scale
        improved = False
        while nfev < max_nfev and damping < DAMPING_MAX and free.any():
            try:
                step = np.zeros(len(x))
                step[free] = -np.linalg.solve(A_hat + damping * np.eye(len(g)), g_hat) / scale
            except np.linalg.LinAlgError:
                damping *= DAMPING_UP
                continue
            x_new = np.clip(x + step, lower, upper)
            r_new = fun(x_new)
            nfev += 1
            cost_new = float(r_new @ r_new)
            if np.isfinite(cost_new) and cost_new < cost:
                improved = True
                break
            damping *= DAMPING_UP
        if not improved:
            break
        moved = np.linalg.norm(x_new - x)
        small = cost - cost_new <= FTOL * cost or moved <= XTOL * (XTOL + np.linalg.norm(x))
        x, r, cost = x_new, r_new, cost_new
        damping = max(damping / DAMPING_DOWN, 1e-12)
        if small:
            break
        J = jac(x)
    return Solution(x, r, nfev)
