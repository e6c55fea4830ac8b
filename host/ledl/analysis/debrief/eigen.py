"""The eigenvalues of the models `ledl estimate` saved in a flight file, for the frequency
room's comparison with the sweeps (frequency.rigid.Reference): this module joins the two
rooms, which do not import each other.

The estimator's lateral model (estimate/model.py) at the saved parameters, the flight
condition of its manoeuvres, the default aircraft constants (the JSON does not keep an
--aircraft file's): its four rigid-body eigenvalues are spiral (the slowest), roll (the
fastest) and the Dutch roll (the other two, a pair or two real roots); the lag model's
fifth, -1/tau, is the rudder lag. Bounds: each free parameter's Cramer-Rao bound through
the eigenvalues' derivatives, the parameters taken independent (the JSON keeps no
covariance; correlated derivatives make this an approximation).
"""
import numpy as np

from ..estimate import model as em
from ..estimate.results import read_hdf5
from ..frequency.rigid import Reference

STEP = 1e-3          # finite-difference step, in parameters' typical sizes


def _theta(params):
    theta = {}
    for n, (prior, _typ) in em.AERO.items():
        p = params.get(n, {})
        v = p.get("estimate")
        theta[n] = float(v) if v is not None else (prior if prior is not None else 0.0)
    return theta


def _rigid_eigenvalues(kind, theta, ac, cond):
    ss = em.matrices(kind, theta, ac, cond)
    lam = np.linalg.eigvals(ss.A[:4, :4])           # the lag state feeds nothing back
    lam = sorted(lam, key=abs)
    spiral, rest = lam[0], lam[1:]
    roll = min(rest, key=lambda v: v.real)
    dutch = [v for v in rest if v is not roll]
    return sorted(dutch, key=lambda v: (v.imag < 0, abs(v))), spiral, roll


def dutch_roll(data, ac=None):
    """(eigenvalues, bounds) of the Dutch roll of one saved estimate (its JSON dict)."""
    ac = ac or em.Aircraft()
    kind = data.get("model", "lag")
    ms = data.get("manoeuvres") or [{}]
    speed = np.mean([m.get("speed", ac.speed) for m in ms])
    alpha = np.mean([m.get("alpha0_deg", ac.alpha0_deg) for m in ms])
    cond = em.condition(ac, speed, alpha)
    params = data.get("parameters", {})
    theta = _theta(params)
    base, _, _ = _rigid_eigenvalues(kind, theta, ac, cond)
    var = np.zeros(len(base), complex)
    for n, p in params.items():
        if n not in em.AERO or p.get("fixed") or p.get("cr_bound") is None:
            continue
        h = STEP * em.AERO[n][1]
        th = dict(theta)
        th[n] += h
        moved, _, _ = _rigid_eigenvalues(kind, th, ac, cond)
        for k, v in enumerate(base):
            d = (min(moved, key=lambda m: abs(m - v)) - v) / h * p["cr_bound"]
            var[k] += complex(d.real ** 2, d.imag ** 2)
    bounds = tuple(complex(np.sqrt(v.real), np.sqrt(v.imag)) for v in var)
    return tuple(complex(v) for v in base), bounds


def references(path):
    """frequency.rigid.Reference per model saved in the flight file's estimate/ group
    (none when it has none). Lateral models give the Dutch roll."""
    out = []
    for kind, data in read_hdf5(path).items():
        if kind not in em.MODELS:
            continue
        try:
            eigs, bounds = dutch_roll(data)
        except (KeyError, ValueError, np.linalg.LinAlgError):
            continue
        out.append(Reference("dutch_roll", f"ledl estimate, {kind} model", eigs, bounds,
                             note="default aircraft constants; bounds from the "
                                  "parameters' Cramer-Rao bounds taken independent"))
    return out
