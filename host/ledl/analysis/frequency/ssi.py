"""Covariance-driven stochastic subspace identification (SSI-COV; Peeters & De Roeck,
MSSP 13, 1999), on arrays: output-only, the structure driven by unmeasured broadband
loads (turbulence, the pilot).

    R_k = E[y(t + k) y(t)^T],  k = 1 .. 2i - 1     (output correlations, l channels)
    T   = block Toeplitz [R_i ... R_1; ... ; R_2i-1 ... R_i]  = O_i G_i
    SVD T = U S V^T;  O = U_n S_n^1/2  (the observability matrix of order n)
    A = O_up^+ O_down,  C = first block row of O
    poles: eig(A) = mu,  lambda = ln(mu) fs,  f = |lambda| / 2 pi,  zeta = -Re lambda / |lambda|
    mode shapes: C psi  (complex, per channel)

One SVD serves every order of the stabilisation diagram. The correlations are computed
per block of the record, so their spread gives the poles' uncertainty (bootstrap over
blocks; Reynders, Pintelon & De Roeck 2008 propagate the same spread analytically).
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Poles:
    order: int
    freq_hz: np.ndarray
    damping: np.ndarray
    shapes: np.ndarray            # (n poles, channels), complex, unit norm
    share: np.ndarray             # of the correlations' sum of squares


def block_correlations(y, lags, block):
    """(n_blocks, lags + 1, l, l): R_k of each block of `block` samples (the blocks'
    mean is the record's estimate; their spread its uncertainty). y: (n, l), zero-mean."""
    n, nch = y.shape
    nb = max(1, n // block)
    out = np.empty((nb, lags + 1, nch, nch))
    for b in range(nb):
        seg = y[b * block:(b + 1) * block] if b < nb - 1 else y[b * block:]
        m = len(seg)
        F = np.fft.rfft(seg, n=2 * m, axis=0)                 # correlation by FFT
        S = np.einsum("fi,fj->fij", F, np.conj(F))
        r = np.fft.irfft(S, axis=0)[:lags + 1]
        out[b] = r / (m - np.arange(lags + 1))[:, None, None]
    return out


def toeplitz(R, i):
    """The block Toeplitz matrix of R_1 .. R_2i-1 (R: (lags + 1, l, l))."""
    nch = R.shape[1]
    lag = i + np.arange(i)[:, None] - np.arange(i)[None, :]          # (i, i): i + r - c
    return R[lag].transpose(0, 2, 1, 3).reshape(i * nch, i * nch)


@dataclass(frozen=True)
class Basis:
    """What every order's state matrix comes from: the Toeplitz matrix's left singular
    vectors U (orthonormal columns), as the products every order needs."""
    first: np.ndarray             # U[:l]: C = first @ psi for the shapes
    cross: np.ndarray             # U_up^T U_down, (N, N): A_n is its leading block ...
    last: np.ndarray              # U[-l:]: ... corrected by (U_up^T U_up)^-1
    gain: np.ndarray              # U^T T[:, -l:]: the input matrix G in U's coordinates
    lags: int                     # how many correlations the Toeplitz matrix holds ...
    energy: float                 # ... and their sum of squares (for modal shares)
    channels: int

    @property
    def max_order(self):
        return self.cross.shape[0]


def decompose(R, i, max_order):
    """The Basis of the Toeplitz matrix of R up to max_order. The state matrix of order
    n is A = S^-1/2 (U_up^+ U_down) S^1/2: similar to U_up^+ U_down, so S drops out of
    the poles and of the shapes (C psi = U[:l] psi_U)."""
    nch = R.shape[1]
    T = toeplitz(R, i)
    U, _, _ = np.linalg.svd(T)
    N = min(max_order, U.shape[1])
    U = U[:, :N]
    return Basis(U[:nch], U[:-nch].T @ U[nch:], U[-nch:], U.T @ T[:, -nch:], 2 * i - 1,
                 float(np.sum(R[1:2 * i] ** 2)), nch)


def poles(basis, order, rate_hz, shares=True):
    """The poles of one model order (conjugate pairs kept once). U_up^T U_up = I - W^T W
    (W the last block row), inverted by Woodbury through an l x l system. shares: also
    each pole's share of the correlations (the bootstrap needs none)."""
    n = order
    W = basis.last[:, :n]
    M = basis.cross[:n, :n]
    try:
        gram_inv_M = M + W.T @ np.linalg.solve(np.eye(basis.channels) - W @ W.T, W @ M)
    except np.linalg.LinAlgError:        # an order as wide as U itself: nothing to shift
        return Poles(order, np.zeros(0), np.zeros(0), np.zeros((0, basis.channels)),
                     np.zeros(0))
    mu, psi = np.linalg.eig(gram_inv_M)
    keep = mu.imag >= 0
    mu, psi = mu[keep], psi[:, keep]
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.log(mu) * rate_hz
        freq = np.abs(lam) / (2 * np.pi)
        zeta = -lam.real / np.abs(lam)
    shapes = basis.first[:, :n] @ psi
    share = _shares(basis, n, mu, psi, shapes) if shares else np.zeros(len(mu))
    norm = np.linalg.norm(shapes, axis=0)
    shapes = shapes / np.where(norm > 0, norm, 1.0)
    good = np.isfinite(freq) & np.isfinite(zeta)
    return Poles(order, freq[good], zeta[good], shapes[:, good].T, share[good])


def _shares(basis, n, mu, psi, shapes):
    """Each pole's share of the correlations R_1..R_2i-1 (sum of squares): the pair's
    rank-one term 2 Re(C psi (psi^-1 G) mu^(k-1)), its decay summed over the lags. A
    pole the noise made carries little of them; a mode a good part."""
    try:
        b = np.linalg.lstsq(psi, basis.gain[:n], rcond=None)[0]     # rows of psi^-1 G
    except np.linalg.LinAlgError:
        return np.zeros(len(mu))
    size = np.linalg.norm(shapes, axis=0) * np.linalg.norm(b, axis=1)
    r2 = np.clip(np.abs(mu) ** 2, 0.0, 1.0 - 1e-9)
    decay = (1.0 - r2 ** basis.lags) / (1.0 - r2)
    return 2.0 * size ** 2 * decay / max(basis.energy, 1e-300)


def mac(a, b):
    """Modal assurance criterion between shape vectors (rows of a against rows of b)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    num = np.abs(a @ np.conj(b).T) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, 1), np.sum(np.abs(b) ** 2, 1))
    return num / np.where(den > 0, den, 1.0)
