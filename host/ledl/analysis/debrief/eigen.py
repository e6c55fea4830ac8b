"""The eigenvalues of the models `ledl estimate` saved in a flight file, for the frequency
room's comparison with the sweeps (frequency.rigid.Reference): this module joins the two
rooms, which do not import each other.

Each saved estimate's axis model (estimate/lateral.py, estimate/longitudinal.py) at the
saved parameters, the flight condition of its manoeuvres, the default aircraft constants
(the JSON does not keep an --aircraft file's). The first four states are the rigid body
and nothing after them (control lags, gust and wing-bending states) feeds back into
them, so their block's eigenvalues are the rigid-body modes: lateral, the Dutch roll is
the pair left when the spiral (the slowest root) and the roll subsidence (the most
negative) are taken out; longitudinal, the short period is the faster pair (the phugoid
the slower). Bounds: each free parameter's Cramer-Rao bound through the eigenvalues'
derivatives, the parameters taken independent (the JSON keeps no covariance; correlated
derivatives make this an approximation).

The estimator's package (and the scipy.signal its model needs, ~2 s to import) is loaded
only for a flight that holds estimates: the debrief's sweeps page asks of every flight.
"""
import h5py
import numpy as np

from ..frequency.rigid import Reference

STEP = 1e-3          # finite-difference step, in parameters' typical sizes
MODE = {"lateral": "dutch_roll", "longitudinal": "short_period"}


def _estimator():
    from .. import estimate
    from ..estimate import model

    return estimate.AXES, model


def _theta(axis, params):
    theta = {}
    for n, (prior, _typ) in axis.AERO.items():
        v = params.get(n, {}).get("estimate")
        theta[n] = float(v) if v is not None else (prior if prior is not None else 0.0)
    return theta


def _mode_eigenvalues(axis, kind, theta, ac, cond):
    """The mode's two eigenvalues (rad/s), the upper half-plane's first."""
    lam = sorted(np.linalg.eigvals(axis.matrices(kind, theta, ac, cond).A[:4, :4]), key=abs)
    if axis.NAME == "lateral":
        rest = lam[1:]                                  # the spiral is the slowest
        roll = min(rest, key=lambda v: v.real)
        pair = [v for v in rest if v is not roll]
    else:
        pair = lam[2:]                                  # the phugoid is the slower pair
    return sorted(pair, key=lambda v: (v.imag < 0, abs(v)))


def mode_eigenvalues(data, ac=None):
    """(mode, eigenvalues, bounds) of one saved estimate (its JSON dict): the Dutch roll
    of a lateral model, the short period of a longitudinal one."""
    axes, em = _estimator()
    axis = axes[data.get("axis", "lateral")]
    ac = ac or em.Aircraft()
    kind = data.get("model", "lag")
    ms = data.get("manoeuvres") or [{}]
    speed = np.mean([m.get("speed", ac.speed) for m in ms])
    alpha = np.mean([m.get("alpha0_deg", ac.alpha0_deg) for m in ms])
    cond = em.condition(ac, speed, alpha)
    params = data.get("parameters", {})
    theta = _theta(axis, params)
    base = _mode_eigenvalues(axis, kind, theta, ac, cond)
    var = np.zeros(len(base), complex)
    for n, p in params.items():
        if n not in axis.AERO or p.get("fixed") or p.get("cr_bound") is None:
            continue
        h = STEP * axis.AERO[n][1]
        th = dict(theta)
        th[n] += h
        moved = _mode_eigenvalues(axis, kind, th, ac, cond)
        for k, v in enumerate(base):
            d = (min(moved, key=lambda m: abs(m - v)) - v) / h * p["cr_bound"]
            var[k] += complex(d.real ** 2, d.imag ** 2)
    bounds = tuple(complex(np.sqrt(v.real), np.sqrt(v.imag)) for v in var)
    return MODE[axis.NAME], tuple(complex(v) for v in base), bounds


def references(path):
    """frequency.rigid.Reference per model saved in the flight file's estimate/ group
    (none when it has none): lateral models give the Dutch roll, longitudinal ones the
    short period."""
    with h5py.File(path, "r") as h5:
        if "estimate" not in h5:
            return []
    axes, _ = _estimator()
    from ..estimate.results import read_hdf5

    out = []
    for key, data in read_hdf5(path).items():
        if data.get("axis", "lateral") not in axes or data.get("model") not in \
                axes[data.get("axis", "lateral")].MODELS:
            continue
        try:
            mode, eigs, bounds = mode_eigenvalues(data)
        except (KeyError, ValueError, TypeError, np.linalg.LinAlgError):
            continue
        out.append(Reference(mode, f"ledl estimate, {data.get('axis', 'lateral')} "
                                   f"{data['model']} model", eigs, bounds,
                             note="default aircraft constants; bounds from the "
                                  "parameters' Cramer-Rao bounds taken independent"))
    return out
