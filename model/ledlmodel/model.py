"""The whole aircraft as one linear system, its signals, and its modes.

Assembly order (each block may use signals of the earlier ones; nothing feeds back
into an earlier block except through the rigid-body equations themselves):

    gust filters (atmosphere) -> control lags and tail-boom paths (structure)
    -> lateral and longitudinal rigid body -> strain and sensor mode filters (structure)

Inputs (per 200 Hz tick, held over the tick): the control deflections de, dr, da (rad),
the four gust noises and the thermal updraft (atmosphere), and the four pedalling
forces (pilot). ``signals()`` turns a run's states and inputs into the physical
quantities the sensors look at (SI units, increments about trim).
"""

import math

import numpy as np

from . import atmosphere, lateral, longitudinal, pilot, structure
from .linsys import LinSys, Sig, discretize, sig
from .params import G, Params, R

CONTROLS = ("de", "dr", "da")


class Model:
    def __init__(self, P=None):
        self.P = P = P or Params()
        s = self.sys = LinSys()
        s.input(*CONTROLS)
        gust = atmosphere.build(s, P)
        s.input(*pilot.INPUTS)
        ctl = structure.control_paths(s, P, {c: sig(c) for c in CONTROLS})
        lat = lateral.build(s, P, gust, ctl["dr_eff"], ctl["da_eff"], sig("ped_roll"))
        lon = longitudinal.build(s, P, gust, ctl["de_eff"], sig("ped_heave"),
                                 sig("ped_pitch"), sig("ped_thrust"))
        loads = self._loads(lat, lon, ctl)
        filt, pick = structure.strain_filters(s, P, loads, self._gust_loads(gust["local"]))
        self.sigs = self._signals(gust, ctl, lat, lon, filt, pick)
        self.A, self.B = s.matrices()
        rows = [s.rows(v) for v in self.sigs.values()]
        self._Cx = np.array([r[0] for r in rows])
        self._Cu = np.array([r[1] for r in rows])
        self._disc = {}

    def _loads(self, lat, lon, ctl):
        P = self.P
        af, la, lo = P.airframe, P.lateral, P.longitudinal
        V, qbar = af.speed, af.qbar
        b_2v = af.span / (2 * V)
        # wing rolling moment (everything in Cl but the rudder), share felt at a gauge
        _, Cl_wing, _ = lateral.coefficients(
            la, b_2v, lat["beta_air"], lat["p_air"], sig("r"), Sig(), ctl["da_eff"])
        asym = Cl_wing * (af.wing_roll_share * qbar * af.area * af.span)
        drag = (lon["u_air"] * (2 * af.CD / V) + lon["alpha_air"] * lo.CDalpha) \
            * (qbar * af.area)
        fore_aft = sig("ped_thrust") - drag
        eps_a = 2 * lo.CLalpha / (math.pi * af.span ** 2 / af.area)
        tail_lift = (lon["alpha_air"] * (1 - eps_a) + sig("q") * (lo.tail_arm / V)
                     + ctl["de_eff"]) * (qbar * lo.stab_area * lo.stab_lift_slope)
        tail_up = tail_lift * af.tail_gauge_to_stab - lon["nz"] * af.tail_weight_moment
        # the seed: tail side = qbar S l (Cy_dR x_lag + Cy_beta beta) + bias
        tail_side = (ctl["dr_lag"] * (la.Cydr * R) + lat["beta_air"] * (la.Cybeta * R)) \
            * (qbar * af.area * af.tail_gauge_to_rudder)
        return {"sym": lon["nz"], "asym": asym, "fore_aft": fore_aft,
                "tail_up": tail_up, "tail_side": tail_side}

    def _gust_loads(self, local):
        """The local gusts' loads on the structure, in each load group's units (empty
        without local gusts): lift of the wing's uneven gusts as load factor and as a
        rolling moment at the lift-wire gauge, the chordwise force of the lift they tilt,
        the stabiliser's lift at the tail gauge (structure.GUST_SHARES spreads them)."""
        if not local:
            return {}
        af, lo, V = self.P.airframe, self.P.longitudinal, self.P.airframe.speed
        lift_per_w = af.qbar * af.area * lo.CLalpha / V          # N per m/s of gust
        weight = af.mass * G
        stab = af.qbar * lo.stab_area * lo.stab_lift_slope / V
        return {"sym": local["sym"] * (lift_per_w / weight),
                "asym": local["asym"] * (lift_per_w * af.span / 4 * af.wing_roll_share),
                "fore_aft": local["sym"] * (weight / V),
                "tail_up": local["tail"] * (stab * af.tail_gauge_to_stab)}

    def _signals(self, gust, ctl, lat, lon, filt, pick):
        s, af = self.sys, self.P.airframe
        z = Sig()
        out = {
            "p": sig("p") + pick.get("p", z), "q": sig("q") + pick.get("q", z),
            "r": sig("r") + pick.get("r", z),
            "pdot": s.deriv("p"), "qdot": s.deriv("q"), "rdot": s.deriv("r"),
            "fx": lon["fx"] + pick.get("ax", z), "fy": lat["fy"] + pick.get("ay", z),
            "fz_up": lon["nz"] * G + pick.get("az", z),
            "nz": lon["nz"],
            "wing_sym": filt["sym"] * af.wing_moment_1g
            + filt["fore_aft"] * af.fore_aft_crosstalk,
            "wing_asym": filt["asym"],
            "tail_up": filt["tail_up"], "tail_side": filt["tail_side"],
            "alpha_air": lon["alpha_air"], "beta_air": lat["beta_air"],
            "u_air": lon["u_air"],
            "de": sig("de"), "dr": sig("dr"), "da": sig("da"),
            "dr_eff": ctl["dr_eff"], "de_eff": ctl["de_eff"], "da_eff": ctl["da_eff"],
            "gust_u": gust["u"], "gust_v": gust["v"], "gust_w": gust["w"],
            "gust_p": gust["p"],
        }
        return out

    # -- running -------------------------------------------------------------------
    def discrete(self, dt):
        if dt not in self._disc:
            self._disc[dt] = discretize(self.A, self.B, dt)
        return self._disc[dt]

    def signals(self, X, U):
        Y = X @ self._Cx.T + U @ self._Cu.T
        return {name: Y[:, i] for i, name in enumerate(self.sigs)}

    @property
    def n_states(self):
        return len(self.sys.states)

    def input_index(self, name):
        return self.sys.inputs.index(name)

    # -- modes ---------------------------------------------------------------------
    def eigenvalues(self):
        return np.linalg.eigvals(self.A)

    def rigid_modes(self):
        """Rigid-body modes from the 4x4 lateral and longitudinal blocks.

        Each mode: eigenvalues, natural frequency (Hz) and damping ratio; a pair of real
        roots is reported as the equivalent second-order pair (wn^2 = l1 l2).
        """
        st = self.sys.states
        def block(names):
            i = [st.index(n) for n in names]
            return np.sort_complex(np.linalg.eigvals(self.A[np.ix_(i, i)]))
        lon = sorted(block(("u", "alpha", "q", "theta")), key=abs)
        lat = sorted(block(("beta", "p", "r", "phi")), key=abs)
        return {
            "phugoid": _pair(lon[0], lon[1]),
            "short_period": _pair(lon[2], lon[3]),
            "spiral": _single(lat[0]),
            "dutch_roll": _pair(lat[1], lat[2]),
            "roll": _single(lat[3]),
        }


def _pair(l1, l2):
    wn = math.sqrt(abs((l1 * l2).real))
    zeta = -(l1 + l2).real / (2 * wn)
    return {"eig": (complex(l1), complex(l2)), "freq_hz": wn / (2 * math.pi),
            "zeta": zeta}


def _single(l1):
    return {"eig": (complex(l1),), "time_constant_s": -1.0 / l1.real}
