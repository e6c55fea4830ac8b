"""A frequency-domain fit of a channel group's output spectral matrix with a sum of
modal terms: the second kind of modal estimator beside SSI-COV (issue 23, fourth pass).

The output correlations of a structure driven by broadband loads are a sum of damped
exponentials, one pair per pole (what SSI-COV models in the time domain):

    R(tau) = sum_r C_r Re(mu_r^tau) + D_r Im(mu_r^tau),   tau >= 0,  R(-tau) = R(tau)^T
    mu_r = exp(lambda_r / fs),  lambda_r = -zeta w + i w sqrt(1 - zeta^2)

and Welch's estimate of the spectral matrix is, in expectation, exactly the Fourier
transform of R(tau) times the autocorrelation of the data window (no leakage bias: the
model is the expected estimate, not the spectrum). Given the poles, the residues C_r,
D_r (real, channels x channels) and a white floor enter linearly: variable projection
(Golub & Pereyra 1973) leaves two nonlinear parameters per pole, fitted by the bounded
Levenberg-Marquardt of levmar.py; each bin weighted by its segments' scatter (smoothed
over neighbouring bins: a bin's own scatter is too noisy a weight), then by the first
fit's own model variances (model_weights). Bounds from the curvature (Cramer-Rao of the
weighted least squares, scaled by the fit's chi-square, times CR_INFLATION).
A caller (mlpass.py) adds heavily damped background poles (the load's colour, the
high-pass, the recording filter) and leaves out the bins near the pedalling lines.
"""
from typing import NamedTuple

import numpy as np

from . import levmar

SCATTER_SMOOTH_BINS = 5     # the weights: the segments' scatter averaged over this many
#                             bins (one bin's scatter from ~19 segments is +-16 %)
CR_INFLATION = 2.0          # the Cramer-Rao bounds of independent bins, times this: a Welch
#                             bin's matrix elements are correlated (Wishart) and so are
#                             neighbouring Hann bins; on records of known modes with the
#                             model exact (tests/analysis/test_mlfit.py's kind, 12 seeds,
#                             300 s) the errors were 1.7-2.7 of the bare bounds (rms)
MAX_NFEV = 60               # LM evaluations per fit (most converge in 10-40 from SSI's poles)


class Spectra(NamedTuple):
    freq: np.ndarray        # (nf,) Hz, the Welch bins
    segments: np.ndarray    # (K, nf, l, l) complex: each segment's periodogram matrix
    lag_window: np.ndarray  # (M,) the data window's autocorrelation over lags, w2(0) = 1
    rate_hz: float


def segment_spectra(Y, rate_hz, segment_s, overlap=0.5):
    """Spectra of Y (n, l): per Hann segment of segment_s, the periodogram matrix
    X X^H / (fs sum w^2), one-sided bins below Nyquist."""
    n, nch = Y.shape
    M = int(round(segment_s * rate_hz))
    step = max(1, int(round(M * (1 - overlap))))
    w = np.hanning(M + 2)[1:-1]
    starts = range(0, n - M + 1, step)
    X = np.stack([np.fft.rfft(w[:, None] * Y[a:a + M], axis=0) for a in starts])
    P = np.einsum("kfi,kfj->kfij", X, np.conj(X)) / (rate_hz * np.sum(w ** 2))
    c = np.correlate(w, w, "full")[M - 1:]
    return Spectra(np.fft.rfftfreq(M, 1 / rate_hz), P, c / c[0], float(rate_hz))


class Data(NamedTuple):
    """What a fit sees: the mean spectral matrix on the fitted bins, as real
    observations, with their weights."""
    keep: np.ndarray        # indices of the fitted bins in Spectra.freq
    y: np.ndarray           # observations: Re of diagonal, Re and Im above it, per bin
    weight: np.ndarray      # 1 / sigma of each
    pairs: tuple            # ((i, j), ...) in the order the observations hold them


def _pairs(nch):
    return tuple((i, j) for i in range(nch) for j in range(i, nch))


def _blocks(pairs):
    """(i, j, imaginary) of each block of the observation vector, in its order: the
    real part of every pair, then its imaginary part off the diagonal."""
    out = []
    for i, j in pairs:
        out.append((i, j, False))
        if i != j:
            out.append((i, j, True))
    return out


def _stack(G, pairs):
    """(nf, l, l) complex -> the real observation vector."""
    return np.concatenate([G[:, i, j].imag if imaginary else G[:, i, j].real
                           for i, j, imaginary in _blocks(pairs)])


def fit_data(sp, band_hz, excluded=()):
    """Data for the bins of band_hz not within any (lo, hi) of `excluded`, from the mean
    of the segments."""
    f = sp.freq
    ok = (f >= band_hz[0]) & (f <= band_hz[1])
    for lo, hi in excluded:
        ok &= ~((f >= lo) & (f <= hi))
    keep = np.flatnonzero(ok)
    S = sp.segments
    G = S.mean(axis=0)
    pairs = _pairs(G.shape[1])
    y = _stack(G[keep], pairs)
    scatter = _stack(np.std(S.real, axis=0)[keep] + 1j * np.std(S.imag, axis=0)[keep],
                     pairs) / np.sqrt(len(S))
    nk = len(keep)
    kernel = np.ones(SCATTER_SMOOTH_BINS) / SCATTER_SMOOTH_BINS
    sigma = np.concatenate([np.convolve(scatter[a:a + nk] ** 2, kernel, "same")
                            for a in range(0, len(scatter), nk)]) ** 0.5
    floor = 1e-3 * np.median(sigma[sigma > 0]) if np.any(sigma > 0) else 1.0
    return Data(keep, y, 1.0 / np.maximum(sigma, floor), pairs)


def _pole_bases(sp, keep, freq_hz, damping, derivatives=False):
    """(poles, fitted bins) complex: the expected Welch estimate E of a correlation
    mu^tau for tau >= 0 (half weight at tau = 0), per pole (Re(mu^tau) gives (E(f) +
    conj E(-f)) / 2: both come from one FFT); with derivatives, also d/d log f and
    d/d log zeta of that estimate."""
    w = 2 * np.pi * np.asarray(freq_hz, float)
    z = np.clip(np.asarray(damping, float), 0.0, 0.999)
    root = np.sqrt(1 - z ** 2)
    lam = -z * w + 1j * w * root
    M = len(sp.lag_window)
    tau = np.arange(M)
    h = sp.lag_window.copy()
    h[0] *= 0.5
    seq = np.exp(np.outer(lam, tau) / sp.rate_hz) * h              # (poles, M)
    seqs = [seq]
    if derivatives:
        dseq = seq * tau / sp.rate_hz
        seqs += [dseq * lam[:, None], dseq * (z * (-w - 1j * w * z / root))[:, None]]
    out = []
    for q in seqs:
        F = np.fft.fft(q, axis=1) / sp.rate_hz
        pos, neg = F[:, keep], np.conj(F[:, (-keep) % M])
        out.append(((pos + neg) / 2, (pos - neg) / 2j))            # Re, Im parts of mu^tau
    return out


def _template(pairs, nch):
    """(observation blocks, l*l, 2): how a residue R_ab of a pole adds Re B and Im B of
    its basis B to each block (G = G+ + G+^H: R_ab in G+_ab, its conjugate in G_ba)."""
    blocks = _blocks(pairs)
    T = np.zeros((len(blocks), nch * nch, 2))
    for k, (i, j, imaginary) in enumerate(blocks):
        for a in range(nch):
            for b in range(nch):
                p = a * nch + b
                direct = (a, b) == (i, j)
                mirrored = (b, a) == (i, j)
                if not imaginary:
                    T[k, p, 0] = direct + mirrored
                else:                       # Im(B) from R_ij, -Im(B) from conj R_ji
                    T[k, p, 1] = direct - mirrored
    return T


def _columns(T, B):
    """(observations, poles * 2 * l * l): the design columns of bases B (a pair
    (Bc, Bs) of (poles, bins) complex arrays), per pole C then D."""
    cols = []
    for Bx in B:                                           # Bc, then Bs
        parts = np.stack([Bx.real, Bx.imag], axis=2)       # (poles, bins, 2)
        cols.append(parts[:, None] @ T.transpose(0, 2, 1)[None])  # (poles, blocks, bins, l*l)
    A = np.stack(cols, axis=1)                             # (poles, 2, blocks, bins, l*l)
    r, _, nb, nf, pp = A.shape
    return A.transpose(2, 3, 0, 1, 4).reshape(nb * nf, r * 2 * pp)


def design(sp, data, freq_hz, damping, derivatives=False):
    """The design matrix (observations, linear parameters): per pole C_r and D_r (l x l,
    real), then the white floor (symmetric); with derivatives also the columns'
    derivatives by each pole's log f and log zeta, [(dA/dlogf, dA/dlogz) per pole]."""
    nch = sp.segments.shape[2]
    T = _template(data.pairs, nch)
    bases = _pole_bases(sp, data.keep, freq_hz, damping, derivatives)
    nk = len(data.keep)
    # the white floor: R(0) = N (symmetric) adds N / fs to the real parts
    real_parts = [p for p in range(len(T)) if T[p, :, 0].any()]
    floor = np.zeros((len(T) * nk, len(real_parts)))
    for c, k in enumerate(real_parts):
        floor[k * nk:(k + 1) * nk, c] = 1.0 / sp.rate_hz
    A = np.column_stack([_columns(T, bases[0]), floor])
    if not derivatives:
        return A
    return A, [_columns(T, d) for d in bases[1:]]


class Fit(NamedTuple):
    freq_hz: np.ndarray
    damping: np.ndarray
    freq_bound: np.ndarray      # 1 sigma (Cramer-Rao, scaled by chi-square / dof)
    damping_bound: np.ndarray
    share: np.ndarray           # each pole's share of the fitted spectra's trace
    chi2: float                 # weighted sum of squares at the optimum
    dof: int
    linear: np.ndarray          # the linear parameters
    model: np.ndarray           # the fitted observations (unweighted)


def model_weights(sp, data, model):
    """Data with weights from a fit's model spectra (Fit.model; Whittle: a Welch
    estimate's scatter is that of a complex Wishart variable of the true matrix), so a
    bin that drew low is not weighted up; the effective number of segments from the
    data's scatter where the model says it should be one."""
    G = _unstack(model, data.pairs, sp.segments.shape[2])
    d = np.real(np.einsum("fii->fi", G))
    d = np.maximum(d, 1e-6 * max(float(d.max()), 1e-300))
    parts = []
    for i, j in data.pairs:
        g = G[:, i, j]
        if i == j:
            parts.append(d[:, i] ** 2)
        else:
            parts.append(np.maximum((d[:, i] * d[:, j] + g.real ** 2 - g.imag ** 2) / 2, 0))
            parts.append(np.maximum((d[:, i] * d[:, j] - g.real ** 2 + g.imag ** 2) / 2, 0))
    var = np.concatenate(parts)
    var = np.maximum(var, 1e-6 * float(np.max(var)))
    k_eff = np.median(var / np.maximum(1.0 / data.weight ** 2, 1e-300))
    return data._replace(weight=np.sqrt(k_eff / var))


def _unstack(v, pairs, nch):
    blocks = _blocks(pairs)
    nk = len(v) // len(blocks)
    G = np.zeros((nk, nch, nch), complex)
    for k, (i, j, imaginary) in enumerate(blocks):
        G[:, i, j] += (1j if imaginary else 1.0) * v[k * nk:(k + 1) * nk]
    for i, j in pairs:
        G[:, j, i] = np.conj(G[:, i, j])
    return G


def _solve(sp, data, freq_hz, damping, derivatives=False):
    """(weighted residual, linear parameters, weighted design[, Kaufman's Jacobian of
    the variable-projection residual by each pole's log f, then log zeta])."""
    got = design(sp, data, freq_hz, damping, derivatives)
    A, dA = got if derivatives else (got, None)
    A = A * data.weight[:, None]
    yw = data.y * data.weight
    if not derivatives:
        beta = np.linalg.lstsq(A, yw, rcond=None)[0]
        return yw - A @ beta, beta, A
    Q, Rr = np.linalg.qr(A)
    beta = np.linalg.lstsq(Rr, Q.T @ yw, rcond=None)[0]
    r = yw - A @ beta
    n = len(freq_hz)
    width = dA[0].shape[1] // n                         # one pole's linear parameters
    J = np.empty((len(r), 2 * n))
    for q in range(2):                                  # log f, log zeta
        for k in range(n):
            cols = slice(k * width, (k + 1) * width)
            v = (dA[q][:, cols] * data.weight[:, None]) @ beta[cols]
            J[:, q * n + k] = -(v - Q @ (Q.T @ v))      # the projection's complement
    return r, beta, A, J


def fit(sp, data, freq_hz, damping, freq_limits, damping_limits, max_nfev=MAX_NFEV):
    """Fit poles (starting at freq_hz, damping; each within its (lo, hi) limits) to the
    data. Parameters: log frequency and log damping."""
    freq_hz, damping = np.asarray(freq_hz, float), np.asarray(damping, float)
    n = len(freq_hz)
    lo = np.log(np.concatenate([[a for a, _ in freq_limits], [a for a, _ in damping_limits]]))
    hi = np.log(np.concatenate([[b for _, b in freq_limits], [b for _, b in damping_limits]]))
    x0 = np.clip(np.log(np.concatenate([freq_hz, np.maximum(damping, 1e-3)])), lo, hi)

    def fun(x):
        return _solve(sp, data, np.exp(x[:n]), np.exp(x[n:]))[0]

    def jac(x):
        return _solve(sp, data, np.exp(x[:n]), np.exp(x[n:]), True)[3]

    sol = levmar.minimise(fun, jac, x0, lo, hi, max_nfev=max_nfev)
    f, z = np.exp(sol.x[:n]), np.exp(sol.x[n:])
    r, beta, A, J = _solve(sp, data, f, z, True)
    chi2 = float(r @ r)
    dof = max(1, len(r) - A.shape[1] - 2 * n)
    try:
        cov = np.linalg.pinv(J.T @ J) * chi2 / dof
        sd = CR_INFLATION * np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        sd = np.full(2 * n, np.nan)
    return Fit(f, z, f * sd[:n], z * sd[n:], _shares(sp, data, f, z, beta), chi2, dof, beta,
               (A @ beta) / data.weight)


def _shares(sp, data, f, z, beta):
    """Each pole's share of the sum over the fitted bins of the model's auto spectra."""
    A = design(sp, data, f, z)
    nk = len(data.keep)
    diag = np.concatenate([np.arange(nk) + k * nk for k, (i, j, imaginary)
                           in enumerate(_blocks(data.pairs)) if i == j and not imaginary])
    per = 2 * sp.segments.shape[2] ** 2
    total = max(float(np.sum(np.abs(data.y[diag]))), 1e-300)
    return np.array([float(np.sum(np.abs(A[diag, r * per:(r + 1) * per] @
                                         beta[r * per:(r + 1) * per]))) / total
                     for r in range(len(f))])

