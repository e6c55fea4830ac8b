"""Low-order transfer-function fits to a frequency response, scored by the CIFER cost
(Tischler & Remple ch. 11), by bounded Levenberg-Marquardt (levmar.py; scipy has no
invfreqs, python-control cannot fit measured responses).

    H(s) = K  prod (s + z_i) prod (s^2 + 2 zeta_j wz_j s + wz_j^2)
              ---------------------------------------------------   e^(-tau s)
              prod (s + p_k) prod (s^2 + 2 zeta_l wn_l s + wn_l^2)

The caller asks for the numerator's and denominator's orders; a linear fit
(rational.sk_fit, over a grid of delays) gives the start and says which factors are real
and which pairs (`Layout`). Poles stay stable (p, wn, zeta > 0; a pair with zeta > 1 is
two real roots, so an overdamped mode is one pair), zeros may lie in either half-plane.
The cost over n fit frequencies is

    J = 20/n sum W_g [ (|H| - |T|)^2 + W_p (arg H - arg T)^2 ],   dB and degrees,
    W_g = (1.58 (1 - exp(-gamma^2)))^2      (gamma^2 itself, not squared again)

J <= 100 acceptable, <= 50 indistinguishable in the time domain. Bounds: the Cramer-Rao
bound of each parameter from the information matrix of the weighted residuals, their
variance estimated from the fit (as SIDPAC's fdoe), and CIFER's insensitivity
1/sqrt(diag(information)), both in the parameter's units.
"""
from dataclasses import dataclass

import numpy as np

from . import levmar
from .rational import factor_roots, sk_fit, stable
from .settings import FIT

TWO_PI = 2.0 * np.pi
DELAY_STARTS = (0.0, 0.03, 0.07, 0.12, 0.2, 0.3)   # s: the linear fit's delay grid
REFINED_STARTS = 2        # the best linear fits refined by the nonlinear one
MAX_EVALUATIONS = 200     # per refinement (a converging one takes 10-40)
ZERO_DAMPING_LIMIT = 20.0  # |zeta| of a zero pair: beyond, two real zeros far apart


@dataclass(frozen=True)
class Layout:
    """How many factors of each kind: real zeros, zero pairs, real poles, pole pairs."""
    real_zeros: int = 0
    zero_pairs: int = 0
    real_poles: int = 0
    pole_pairs: int = 1

    @property
    def order(self):
        """(denominator order, numerator order)."""
        return (self.real_poles + 2 * self.pole_pairs, self.real_zeros + 2 * self.zero_pairs)

    def names(self):
        out = ["K"]
        out += [f"z{i + 1}" for i in range(self.real_zeros)]
        for i in range(self.zero_pairs):
            out += [f"wz{i + 1}", f"zeta_z{i + 1}"]
        out += [f"p{i + 1}" for i in range(self.real_poles)]
        for i in range(self.pole_pairs):
            out += [f"wn{i + 1}", f"zeta{i + 1}"]
        return out + ["tau"]

    def log_coordinates(self):
        """Per parameter: fitted as its log (positive ones) or as it is."""
        out = [True] + [False] * self.real_zeros + [True, False] * self.zero_pairs
        return np.array(out + [True] * self.real_poles + [True, True] * self.pole_pairs
                        + [False])


@dataclass(frozen=True)
class Fit:
    layout: Layout
    names: tuple
    values: np.ndarray            # K, zeros (rad/s), pairs (rad/s, 1), poles, tau (s)
    cr_bounds: np.ndarray         # 1 sigma, same units; NaN: not determined
    insensitivity: np.ndarray
    cost: float                   # J
    freq_hz: np.ndarray           # the fit frequencies
    band_hz: tuple

    def params(self):
        return dict(zip(self.names, self.values))

    def response(self, freq_hz):
        return evaluate(self.layout, self.values, np.asarray(freq_hz, float))

    def numerator(self):
        return _poly(self.layout, self.values, zeros=True) * self.values[0]

    def denominator(self):
        return _poly(self.layout, self.values, zeros=False)

    def poles(self):
        return np.roots(self.denominator())

    @property
    def delay_s(self):
        return float(self.values[-1])

    def pole_table(self):
        """[(eigenvalue(s), bound on their real and imaginary parts)]: each real pole
        and each pole pair, from the parameters' Cramer-Rao bounds (independent)."""
        out = []
        for i, n in enumerate(self.names):
            if n.startswith("p"):
                out.append(((-self.values[i],), (complex(self.cr_bounds[i], 0.0),)))
            elif n.startswith("wn"):
                out.append(_pair_eigenvalues(self.values[i], self.values[i + 1],
                                             self.cr_bounds[i], self.cr_bounds[i + 1]))
        return out


def _pair_eigenvalues(w, zeta, bw, bz):
    """Roots of s^2 + 2 zeta w s + w^2 and 1-sigma bounds on their real and imaginary
    parts (first order in the bounds of w and zeta, taken independent)."""
    disc = complex(zeta * zeta - 1.0)
    root = np.sqrt(disc)
    eig = (w * (-zeta + root), w * (-zeta - root))
    out = []
    for sgn in (1.0, -1.0):
        d_w = -zeta + sgn * root
        d_z = w * (-1.0 + sgn * zeta / root) if abs(root) > 1e-9 else complex(np.inf)
        re = np.hypot((d_w * bw).real, (d_z * bz).real)
        im = np.hypot((d_w * bw).imag, (d_z * bz).imag)
        out.append(complex(re, im))
    return eig, tuple(out)


def _factors(st, theta):
    """Split theta into (K, real zeros, zero pairs, real poles, pole pairs, tau)."""
    k = 1
    rz = theta[k:k + st.real_zeros]
    k += st.real_zeros
    zp = theta[k:k + 2 * st.zero_pairs].reshape(-1, 2)
    k += 2 * st.zero_pairs
    rp = theta[k:k + st.real_poles]
    k += st.real_poles
    pp = theta[k:k + 2 * st.pole_pairs].reshape(-1, 2)
    return theta[0], rz, zp, rp, pp, theta[-1]


def evaluate(st, theta, freq_hz):
    s = 1j * TWO_PI * freq_hz
    K, rz, zp, rp, pp, tau = _factors(st, theta)
    H = np.full(len(s), complex(K))
    for z in rz:
        H *= s + z
    for w, zeta in zp:
        H *= s * s + 2 * zeta * w * s + w * w
    for p in rp:
        H /= s + p
    for w, zeta in pp:
        H /= s * s + 2 * zeta * w * s + w * w
    return H * np.exp(-s * tau)


def _poly(st, theta, zeros):
    _, rz, zp, rp, pp, _ = _factors(st, theta)
    out = np.array([1.0])
    for r in (rz if zeros else rp):
        out = np.polymul(out, [1.0, r])
    for w, zeta in (zp if zeros else pp):
        out = np.polymul(out, [1.0, 2 * zeta * w, w * w])
    return out


def gamma_weight(g2):
    """CIFER's W_gamma from the coherence gamma^2."""
    return (1.58 * (1.0 - np.exp(-np.asarray(g2, float)))) ** 2


def fit_points(resp, s=FIT):
    """(freq, H, g2): n log-spaced frequencies over the usable part of the fit band,
    each the nearest grid frequency where the coherence is usable."""
    f = resp.freq_hz
    ok = resp.usable & (f >= s.f_min_hz) & (f <= s.f_max_hz)
    if ok.sum() < s.min_points:
        return None
    lo, hi = f[ok][0], f[ok][-1]
    if hi / lo < s.min_band_ratio:
        return None
    targets = np.geomspace(lo, hi, s.n_points)
    cand = np.flatnonzero(ok)
    idx = sorted({int(cand[np.argmin(np.abs(np.log(f[cand] / t)))]) for t in targets})
    if len(idx) < s.min_points // 2:
        return None
    return f[idx], resp.H[idx], resp.coherence[idx]


_DB = 20.0 / np.log(10.0)          # dB per neper
_DEG = 180.0 / np.pi


def _log_model(st, theta, freq):
    """log T at freq and d log T / d theta, analytically (K's sign in its phase)."""
    s = 1j * TWO_PI * freq
    K, rz, zp, rp, pp, tau = _factors(st, theta)
    logT = np.full(len(s), np.log(complex(K)))
    cols = [np.full(len(s), 1.0 / K, complex)]
    for z in rz:
        logT += np.log(s + z)
        cols.append(1.0 / (s + z))
    for w, zeta in zp:
        q = s * s + 2 * zeta * w * s + w * w
        logT += np.log(q)
        cols += [(2 * zeta * s + 2 * w) / q, 2 * w * s / q]
    for p in rp:
        logT -= np.log(s + p)
        cols.append(-1.0 / (s + p))
    for w, zeta in pp:
        q = s * s + 2 * zeta * w * s + w * w
        logT -= np.log(q)
        cols += [-(2 * zeta * s + 2 * w) / q, -2 * w * s / q]
    logT -= s * tau
    cols.append(-s)
    return logT, np.array(cols).T


def _weighted(st, freq, H, w, s):
    """(residuals(theta), jacobian(theta)) of the cost: J = sum residuals^2."""
    scale = np.sqrt(20.0 / len(freq) * w)
    logH = np.log(H)
    kp = np.sqrt(s.phase_weight) * _DEG

    last = [None, None]           # theta, _log_model(theta): the jacobian is asked for
                                  # where the residuals were just computed

    def model(theta):
        if last[0] is None or not np.array_equal(last[0], theta):
            last[:] = np.array(theta, copy=True), _log_model(st, theta, freq)
        return last[1]

    def res(theta):
        logT, _ = model(theta)
        d = logT - logH
        return np.concatenate([scale * _DB * d.real,
                               scale * kp * np.angle(np.exp(1j * d.imag))])

    def jac(theta):
        _, D = model(theta)
        return np.vstack([scale[:, None] * _DB * D.real, scale[:, None] * kp * D.imag])

    return res, jac


def _limits(st, band, s):
    """Bounds on the internal coordinates (logs where Layout.log_coordinates says)."""
    w_lo, w_hi = np.log(TWO_PI * band[0] / 20.0), np.log(TWO_PI * band[1] * 20.0)
    lo, hi = [-np.inf], [np.inf]
    lo += [-np.inf] * st.real_zeros
    hi += [np.inf] * st.real_zeros
    for _ in range(st.zero_pairs):
        lo += [w_lo, -ZERO_DAMPING_LIMIT]
        hi += [w_hi, ZERO_DAMPING_LIMIT]
    lo += [w_lo] * st.real_poles
    hi += [w_hi] * st.real_poles
    for _ in range(st.pole_pairs):
        lo += [w_lo, np.log(0.005)]
        hi += [w_hi, np.log(20.0)]
    return np.array(lo + [0.0]), np.array(hi + [s.max_delay_s])


def _start(freq, H, w, n_num, n_den, tau):
    """(Layout, theta) from the linear fit at this delay, poles made stable; None."""
    got = sk_fit(freq, H, w, n_num, n_den, tau)
    if got is None:
        return None
    num, den = got
    lead = np.flatnonzero(np.abs(num) > 1e-12 * np.max(np.abs(num)))
    if not lead.size:
        return None
    num = num[lead[0]:]
    z_single, z_pairs = factor_roots(np.roots(num), pair_reals=True)
    p_single, p_pairs = factor_roots(stable(np.roots(den)), pair_reals=True)
    if any(p >= 0 for p in p_single):
        p_single = [min(p, -1e-3) for p in p_single]
    layout = Layout(len(z_single), len(z_pairs), len(p_single), len(p_pairs))
    theta = [num[0]] + [-z for z in z_single]
    theta += [v for wz in z_pairs for v in wz]
    theta += [-p for p in p_single] + [v for wn in p_pairs for v in wn] + [tau]
    return layout, np.array(theta, float)


def _refine(layout, theta0, freq, H, w, band, s):
    """Least-J parameters from theta0 (bounded Levenberg-Marquardt, analytic jacobian)."""
    logs = layout.log_coordinates()
    sign = np.sign(theta0[0]) or 1.0
    res, jac = _weighted(layout, freq, H, w, s)

    def theta_of(x):
        t = np.where(logs, np.exp(np.where(logs, x, 0.0)), x)
        t[0] *= sign
        return t

    def dtheta(x):
        return np.where(logs, np.abs(theta_of(x)), 1.0)

    lo, hi = _limits(layout, band, s)
    x0 = np.where(logs, np.log(np.maximum(np.abs(theta0), 1e-12)), theta0)
    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    with np.errstate(all="ignore"):
        r = levmar.minimise(lambda x: res(theta_of(x)),
                            lambda x: jac(theta_of(x)) * dtheta(x)[None, :],
                            x0, lo, hi, max_nfev=MAX_EVALUATIONS)
    theta = theta_of(r.x)
    return float(np.sum(r.fun ** 2)), theta, jac(theta)


def fit(resp, n_num, n_den, s=FIT):
    """The least-J fit with these numerator and denominator orders to the
    FrequencyResponse; None when fewer than five usable frequencies lie in the band."""
    pts = fit_points(resp, s)
    if pts is None:
        return None
    freq, H, g2 = pts
    w = gamma_weight(g2)
    band = (float(freq[0]), float(freq[-1]))
    starts = []
    for tau in DELAY_STARTS:
        got = _start(freq, H, w, n_num, n_den, tau)
        if got is not None:
            layout, theta = got
            cost = float(np.sum(_weighted(layout, freq, H, w, s)[0](theta) ** 2))
            if np.isfinite(cost):
                starts.append((cost, layout, theta))
    if not starts:
        return None
    best = None
    for _, layout, theta in sorted(starts, key=lambda t: t[0])[:REFINED_STARTS]:
        cost, theta, J = _refine(layout, theta, freq, H, w, band, s)
        if np.isfinite(cost) and (best is None or cost < best[0]):
            best = (cost, layout, theta, J)
    if best is None:
        return None
    cost, layout, theta, J = best
    cr, ins = _information_bounds(J, cost)
    return Fit(layout, tuple(layout.names()), theta, cr, ins, cost, freq, band)


def _information_bounds(J, cost):
    """Cramer-Rao bounds and insensitivities in the parameters' own units: J is the
    residuals' jacobian in those units; their variance per residual from the fit."""
    m, p = J.shape
    info = J.T @ J / (cost / max(m - p, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        try:
            cr = np.sqrt(np.clip(np.diag(np.linalg.inv(info)), 0.0, None))
        except np.linalg.LinAlgError:
            cr = np.full(p, np.nan)
        ins = 1.0 / np.sqrt(np.diag(info))
    return cr, ins


def fit_best(resp, orders, s=FIT):
    """The simplest of `orders` ((numerator, denominator) pairs, in the order given)
    that reaches J <= the excellent cost, else the lowest-J one; None when there is
    nothing to fit."""
    fits = []
    for n_num, n_den in orders:
        f = fit(resp, n_num, n_den, s)
        if f is None:
            continue
        if f.cost <= s.excellent_cost:
            return f
        fits.append(f)
    return min(fits, key=lambda f: f.cost) if fits else None
