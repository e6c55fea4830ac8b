"""Structural flexibility: the Table 4 modes as damped second-order filters.

Each mode is the filter  eta'' + 2 zeta w eta' + w^2 eta = w^2 f(t), unit static gain, so
that a slowly varying load f passes unchanged and a load near the mode's frequency is
amplified up to 1 / (2 zeta). The model uses them in two places, always one-way (a mode
is driven by rigid-body quantities but does not feed back into them), which keeps the
eigenvalues of the whole system exactly the configured ones:

* In the control paths (the seed's explanation of the lag it measured): rudder ->
  aerodynamic lag tau -> tail-boom X-Y bending (mode 11) -> force on the fuselage;
  elevator -> lag -> tail-boom X-Z bending (mode 12). Above a few Hz the controls then
  only shake the boom, as the seed observed. Ailerons: aerodynamic lag only.
* In the strain gauges and the inertial sensors: a load (load factor, wing rolling
  moment, tail loads) is split over the modes of its symmetry with participation shares
  that sum to one (``SHARES``), and each share is filtered by its mode.

The pickups (``PICKUPS``) put some modal motion into the gyros and accelerometers at
the seat: fuselage heave in the symmetric wing modes, roll in the asymmetric ones,
pitch and yaw from the tail boom. Their sizes are estimates chosen to be visible but
small beside the rigid-body signals.
"""

import math

from .linsys import Sig, sig

# load group -> {Table 4 mode: share}; groups: "sym" (load factor, g), "asym" (wing
# rolling moment carried across the lift wire, N m), "fore_aft" (chordwise load, N),
# "tail_up" and "tail_side" (boom bending at the gauges, N m).
SHARES = {
    "sym": {7: 0.85, 13: 0.12, 16: 0.03},
    "asym": {9: 0.80, 14: 0.15, 15: 0.05},
    "fore_aft": {10: 1.0},
    "tail_up": {12: 1.0},
    "tail_side": {11: 0.85, 8: 0.15},
}

# the local gusts' loads (atmosphere._local, model._gust_loads) per group: how much of
# each reaches each mode's generalised force [estimate; small for modes 13, 14 and 16,
# whose pickups at the seat (PICKUPS) would otherwise drown the normal accelerometer and
# the roll gyro in their bending]
GUST_SHARES = {
    "sym": {7: 0.3, 13: 0.05, 16: 0.01},
    "asym": {9: 0.3, 14: 0.05, 15: 0.3},
    "fore_aft": {10: 1.0},
    "tail_up": {12: 1.0},
}

# (group, mode, sensed quantity, "acc" (x eta'') or "rate" (x eta'), coefficient)
PICKUPS = (
    ("sym", 7, "az", "acc", 0.20),        # m of seat heave per g of mode-7 load
    ("sym", 13, "az", "acc", 0.02),
    ("sym", 16, "az", "acc", 0.005),
    ("asym", 9, "p", "rate", 1.0e-5),     # rad of fuselage roll per N m
    ("asym", 14, "p", "rate", 0.5e-5),
    ("tail_up", 12, "q", "rate", 1.0e-5),
    ("tail_side", 11, "r", "rate", 1.0e-5),
    ("tail_side", 11, "ay", "acc", 5.0e-5),
    ("fore_aft", 10, "ax", "acc", 5.0e-4),
)


def mode_filter(sys, tag, mode, source):
    """Add one second-order mode filter driven by source; returns (eta, eta', eta'')."""
    w = 2.0 * math.pi * mode.freq_hz
    eta, rate = f"{tag}.eta", f"{tag}.rate"
    sys.state(eta, rate)
    sys.add(eta, rate)
    sys.add(rate, eta, -w * w)
    sys.add(rate, rate, -2.0 * mode.zeta * w)
    sys.add(rate, source, w * w)
    return sig(eta), sig(rate), sys.deriv(rate)


def lag(sys, name, tau, source):
    """First-order lag x' = (source - x) / tau (tau = 0: pass through)."""
    if tau <= 0:
        return source
    sys.state(name)
    sys.add(name, name, -1.0 / tau)
    sys.add(name, source, 1.0 / tau)
    return sig(name)


def control_paths(sys, P, commands):
    """commands: Sigs 'de', 'dr', 'da' (rad). Returns lagged and effective deflections."""
    la, lo = P.lateral, P.longitudinal
    out = {}
    out["dr_lag"] = lag(sys, "dr_lag", la.tau_rudder, commands["dr"])
    out["da_lag"] = lag(sys, "da_lag", la.tau_aileron, commands["da"])
    out["de_lag"] = lag(sys, "de_lag", lo.tau_elevator, commands["de"])
    out["da_eff"] = out["da_lag"]
    if P.control_through_boom:
        out["dr_eff"] = mode_filter(sys, "dr_boom", P.mode(11), out["dr_lag"])[0]
        out["de_eff"] = mode_filter(sys, "de_boom", P.mode(12), out["de_lag"])[0]
    else:
        out["dr_eff"], out["de_eff"] = out["dr_lag"], out["de_lag"]
    return out


def strain_filters(sys, P, loads, gust_loads=None):
    """Filter each load group through its modes; gust_loads: {group: Sig} of the local
    gusts' loads, spread over the modes by GUST_SHARES (each mode's filter is driven by
    its share of the load and of the gust load: the filters are linear).

    Returns (filtered: {group: Sig}, pickups: {quantity: Sig}).
    """
    filtered, pickups, parts = {}, {}, {}
    gust_loads = gust_loads or {}
    for group, shares in SHARES.items():
        total = Sig()
        for number, share in shares.items():
            source = loads[group]
            gust_share = GUST_SHARES.get(group, {}).get(number, 0.0)
            if group in gust_loads and gust_share:
                source = source + gust_loads[group] * (gust_share / share)
            eta, rate, acc = mode_filter(sys, f"{group}.m{number}", P.mode(number), source)
            parts[(group, number)] = (rate, acc)
            total = total + eta * share
        filtered[group] = total
    for group, number, quantity, kind, k in PICKUPS:
        rate, acc = parts[(group, number)]
        term = (acc if kind == "acc" else rate) * k
        pickups[quantity] = pickups.get(quantity, Sig()) + term
    return filtered, pickups


def configured(P):
    """The configured modes as rows (number, freq_hz, zeta, name)."""
    return [(m.number, m.freq_hz, m.zeta, m.name) for m in P.modes]
