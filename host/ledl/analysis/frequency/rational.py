"""A rational function fitted to a frequency response by linear least squares: the
starting point of the transfer-function fits (tffit.py).

Sanathanan & Koerner (1963): minimise sum |N(jw) - H D(jw)|^2 / |D_prev(jw)|^2, linear
in the coefficients of N and D, and repeat with D_prev the last D: the weights converge
to the true relative error |N/D - H| / |H|. A known delay is taken out of H first
(H e^(jw tau)), so a grid of delays gives a grid of starts. Frequencies are scaled by the
band's geometric middle so the normal equations stay well conditioned.
"""
import numpy as np

SK_ITERATIONS = 8      # the weights settle in 3-6 iterations on sweep data


def sk_fit(freq_hz, H, weight, n_num, n_den, tau=0.0, iterations=SK_ITERATIONS):
    """(numerator, denominator) polynomial coefficients in s (rad/s), highest power
    first, denominator monic; weight: per-frequency weight of the relative error."""
    w = 2.0 * np.pi * np.asarray(freq_hz, float)
    w0 = float(np.sqrt(w[0] * w[-1]))
    s = 1j * w / w0
    Hd = H * np.exp(1j * w * tau)
    base = np.sqrt(np.asarray(weight, float)) / np.abs(Hd)
    S_num = np.vander(s, n_num + 1)                  # s^m ... 1
    S_den = np.vander(s, n_den + 1)[:, 1:]           # s^(n-1) ... 1 (monic)
    d_prev = np.ones(len(s), complex)
    num = den = None
    for _ in range(iterations):
        r = base / np.abs(d_prev)
        # N(s) - H (s^n + sum d_k s^k) = 0  ->  [S_num, -H S_den] c = H s^n
        A = np.hstack([S_num, -Hd[:, None] * S_den]) * r[:, None]
        b = Hd * s ** n_den * r
        Ar = np.vstack([A.real, A.imag])
        br = np.concatenate([b.real, b.imag])
        c, *_ = np.linalg.lstsq(Ar, br, rcond=None)
        num = c[:n_num + 1]
        den = np.concatenate([[1.0], c[n_num + 1:]])
        d_prev = np.polyval(den, s)
        if not np.all(np.isfinite(d_prev)) or np.any(np.abs(d_prev) == 0):
            return None
    # back to s in rad/s: p(s / w0) -> coefficients times w0^-k
    num = num * w0 ** -np.arange(n_num, -1, -1.0)
    den = den * w0 ** -np.arange(n_den, -1, -1.0)
    return num / den[0], den / den[0]


def stable(roots):
    """Poles reflected into the left half-plane (a fit that leaves one on the right is
    read as its stable twin: the sweep cannot tell them apart in magnitude)."""
    return np.where(roots.real > 0, -roots.real + 1j * roots.imag, roots)


def factor_roots(roots, pair_reals):
    """Roots -> (singles, pairs): complex pairs as (w, zeta); real roots r as singles
    (factor s - r), or, when pair_reals, two by two as pairs with |zeta| >= 1 (a
    stable overdamped pair when both are negative) where their signs agree."""
    roots = np.asarray(roots, complex)
    cplx = [r for r in roots if r.imag > 1e-9 * max(1.0, abs(r))]
    reals = sorted(float(r.real) for r in roots if abs(r.imag) <= 1e-9 * max(1.0, abs(r)))
    pairs = [(abs(r), -r.real / abs(r)) for r in cplx]
    singles = []
    if pair_reals:
        for sign in (-1.0, 1.0):
            same = [r for r in reals if np.sign(r) == sign or (r == 0 and sign < 0)]
            while len(same) >= 2:
                a, b = same.pop(0), same.pop(0)
                w = np.sqrt(max(a * b, 1e-12))
                pairs.append((w, -(a + b) / (2.0 * w)))
            singles += same
    else:
        singles = reals
    return singles, pairs
