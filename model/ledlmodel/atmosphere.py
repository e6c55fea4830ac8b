"""Calm dawn air: Dryden turbulence, and optional late-morning thermals.

Dryden forming filters (MIL-F-8785C), driven by white noise of intensity pi so that each
output has the stated standard deviation (one-sided spectra in rad/s):

    u_g: sigma_u sqrt(2 L_u / (pi V)) / (1 + T_u s),            T = L / V
    v_g: sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) T_v s) / (1 + T_v s)^2
    w_g: sigma_w sqrt(L_w / (pi V)) (1 + sqrt(3) T_w s) / (1 + T_w s)^2
    p_g: sigma_p sqrt(2 T_p / pi) / (1 + T_p s),  sigma_p = sigma_w sqrt(3 L_w / (b/2)^3),
         T_p = L_w / V

MIL-F-8785C's roll gust (break at pi V / 4b) assumes a span small beside L_w; here the
span is ten vertical scales, so p_g is the least-squares roll rate of a spanwise field of
w-gusts each correlated over ~L_w: variance 3 sigma_w^2 L_w / (b/2)^3 (0.26 deg/s at
sigma_w = 0.1 m/s, close to the MIL value) but correlated only over L_w / V (0.45 s, not
5.7 s). The MIL form would put twenty times more power below 0.1 Hz and walk the bank
angle and sideslip by degrees.

The aircraft's lift answers the spanwise average of the vertical gusts, not the point
value: over a span of b >> L_w that average has variance sigma_w^2 * 2 L_w / b, so w_g
is scaled by sqrt(2 L_w / b) (0.45). sigma_w stays the point intensity, as in the
standards. Without this the 37 N/m^2 wing loading (0.8 g of load factor per m/s of
vertical gust) turns calm dawn air into 0.1 g of vertical acceleration.

Gust penetration: a wing entering a gust builds its lift over a few chords of travel
(Kuessner's function); a first-order lag of 2 c / V (0.23 s) on the vertical gust
stands for it, and keeps the load factor from following every roughness of the field.

The second-order filters are two cascaded lags z1 = n / (1 + T s), z2 = z1 / (1 + T s)
with output K (sqrt(3) z1 + (1 - sqrt(3)) z2). At 3.5 m the scales are L_w = h and
L_u = L_v = h / (0.177 + 0.000823 h)^1.2 (h in ft), about 26 m: vertical gusts are short
(T_w = 0.45 s), horizontal ones long (3.3 s). The defaults are low intensity (sigma_w
0.1 m/s) for the still, overcast mornings the seed's best data came from.

Thermals: the lakebed heats after ~10:00 and "contaminates mostly the angle-of-attack
data". ``thermals=True`` adds Gaussian updrafts met along the flight path (an
exogenous input w_th, m/s up, generated in ``thermal_updraft``) and raises sigma_w.
"""

import math

import numpy as np

from .linsys import sig

NOISES = ("n_u", "n_v", "n_w", "n_p")
# local vertical gusts that load the structure (Atmosphere.local_gusts): the part of the
# wing's gust field the spanwise average leaves out, symmetric and antisymmetric, and the
# gust at the stabiliser, 6 m (two L_w) behind the wing
LOCAL = ("n_ws", "n_wa", "n_wt")


def build(sys, P):
    """Add the gust filter states; returns Sigs for u, v, w (m/s, body axes, w down), p."""
    at, V, b = P.atmosphere, P.airframe.speed, P.airframe.span
    sw = at.thermal_sigma_w if at.thermals else at.sigma_w
    suv = at.sigma_uv
    if at.thermals and at.sigma_w > 0:
        suv *= sw / at.sigma_w
    sys.input(*NOISES, "w_th")
    out = {}

    T = at.L_uv / V
    sys.state("ug")
    sys.add("ug", "ug", -1.0 / T)
    sys.add("ug", "n_u", suv * math.sqrt(2 * at.L_uv / (math.pi * V)) / T)
    out["u"] = sig("ug")

    # the wing meets the spanwise average of the vertical gusts (b >> L_w)
    sw_span = sw * min(1.0, math.sqrt(2 * at.L_w / b))
    for axis, sigma, L in (("v", suv, at.L_uv), ("w", sw_span, at.L_w)):
        T = L / V
        z1, z2 = f"{axis}g1", f"{axis}g2"
        sys.state(z1, z2)
        sys.add(z1, z1, -1.0 / T)
        sys.add(z1, "n_" + axis, 1.0 / T)
        sys.add(z2, z2, -1.0 / T)
        sys.add(z2, z1, 1.0 / T)
        K = sigma * math.sqrt(L / (math.pi * V))
        out[axis] = sig(z1, K * math.sqrt(3.0)) + sig(z2, K * (1.0 - math.sqrt(3.0)))
    # gust penetration (Kuessner): lift builds over ~2 chords of travel
    tk = 2.0 * P.airframe.chord / V
    sys.state("wk")
    sys.add("wk", "wk", -1.0 / tk)
    sys.add("wk", out["w"], 1.0 / tk)
    out["w"] = sig("wk") - sig("w_th")       # updraft is -w (w positive down)

    T = at.L_w / V
    sigma_p = sw * math.sqrt(3 * at.L_w / (b / 2) ** 3)
    K = sigma_p * math.sqrt(2 * T / math.pi)
    sys.state("pg")
    sys.add("pg", "pg", -1.0 / T)
    sys.add("pg", "n_p", K / T)
    out["p"] = sig("pg")
    out["local"] = _local(sys, P, sw) if at.local_gusts > 0 else {}
    return out


# the band of the local gusts' loads (_local): a gust pattern of a few metres swept past
# the wing at V loads a bending mode over a band far flatter than the point spectrum
# [estimate: from the mode frequencies of Table 4; below the band the field's slow part
# is the average the rigid body answers]
LOCAL_BAND_HZ = (0.3, 3.0)


def _local(sys, P, sw):
    """The local vertical gusts (m/s, down) that load the structure but not the rigid body.

    Over a span of ten L_w the field has, besides its spanwise average (what lifts the
    aircraft) and its first moment (the roll gust), a rest of variance
    sigma_w^2 (1 - 2 L_w / b) that bends the wing; split into a symmetric and an
    antisymmetric part of half of it each. The stabiliser, 6 m behind, meets a gust of
    its own (uncorrelated over two L_w). Each is band-limited white noise over
    LOCAL_BAND_HZ (a first-order low-pass, then a first-order high-pass). Their net forces
    and moments on the rigid body are left out (zero by construction for the wing's; the
    tail's is the price of a structure-only model). Scaled by Atmosphere.local_gusts (0:
    none, the model before)."""
    at, af = P.atmosphere, P.airframe
    rest = sw * at.local_gusts * math.sqrt(max(0.0, 1.0 - 2 * at.L_w / af.span))
    sigmas = {"sym": rest / math.sqrt(2), "asym": rest / math.sqrt(2),
              "tail": sw * at.local_gusts}
    t_hi, t_lo = (1.0 / (2 * math.pi * f) for f in LOCAL_BAND_HZ[::-1])
    out = {}
    sys.input(*LOCAL)
    for (name, sigma), noise_in in zip(sigmas.items(), LOCAL):
        g, h = f"wl_{name}", f"wlh_{name}"
        sys.state(g, h)
        sys.add(g, g, -1.0 / t_hi)                       # low-pass, sigma at its output
        sys.add(g, noise_in, sigma * math.sqrt(2 * t_hi / math.pi) / t_hi)
        sys.add(h, h, -1.0 / t_lo)                       # h follows g's slow part
        sys.add(h, g, 1.0 / t_lo)
        out[name] = sig(g) - sig(h)
    return out


def noise(rng, n, dt, names=NOISES):
    """White-noise inputs for the filters: intensity pi, held over each step."""
    return rng.standard_normal((n, len(names))) * math.sqrt(math.pi / dt)


def thermal_updraft(P, t, rng_seed):
    """Updraft (m/s, up) met at times t (s): Gaussian cores at random spacing.

    Deterministic in rng_seed and absolute time, so any block of t gives the same field.
    """
    at, V = P.atmosphere, P.airframe.speed
    if not at.thermals:
        return np.zeros_like(t)
    span = float(np.max(t)) * V + 4 * at.thermal_spacing
    n = int(span / at.thermal_spacing) + 2
    # separate streams: a longer draw only appends, so every block sees the same field
    centres = np.cumsum(np.random.default_rng([rng_seed, 7]).exponential(
        at.thermal_spacing, n))
    peaks = at.thermal_updraft * np.random.default_rng([rng_seed, 8]).uniform(0.5, 1.0, n)
    x = np.asarray(t)[:, None] * V
    return (peaks * np.exp(-0.5 * ((x - centres) / (0.5 * at.thermal_width)) ** 2)).sum(1)
