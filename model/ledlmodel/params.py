"""Every number the flight model uses, with where it comes from.

Sources are tagged in the comments:

* ``[seed T3]`` etc.: the seed paper (``shared/seed/light-eagle-flight-test.txt``),
  Table 3, Table 4, Table 6, Fig. 5, Fig. 6, or the running text.
* ``[tuned to Fig. 5]``: not given by the seed; chosen so that the model reproduces a
  figure the seed reports (see ``docs/FLIGHTMODEL.md`` for the derivation).
* ``[estimate]``: not in the seed; a textbook or strip-theory estimate for an aircraft of
  this geometry, stated with its reasoning. Change freely.

Units are SI and radians except where a name says otherwise: the lateral derivatives
keep the seed's (pEst's) convention, per *degree* for beta and the control deflections
and per *radian of pb/2V* for the rates, so that Table 6 can be typed in unchanged.

Table 3 misprint: the seed prints Ix = 392 kg m^2 *with* apparent mass against 2002
without. Apparent mass can only add inertia; the air enclosed in the wing alone
(0.16 kg/m over 34.7 m) adds about 0.56e3 kg m^2 and strip-theory apparent mass another
~1.4e3, so the printed value has lost a digit: we use 3920 kg m^2 (``Ix``). The other two
with-apparent-mass values (Iy 340, Iz 2910) are consistent and used as printed.
"""

from dataclasses import dataclass, field, fields, replace
import math

DEG = math.pi / 180.0
G = 9.81
R = 180.0 / math.pi  # degrees per radian: the seed's (and pEst's) R = 57.3

# Table 6 of the seed, all three columns, for reference and for overrides
# (beta and deflection derivatives per degree, rate derivatives per rad of pb/2V).
TABLE6 = {
    #            QUADPAN      pEst rigid    pEst with lag
    "Cy0":     (0.0,         0.04247,      0.03315),
    "Cybeta":  (-0.0070,     -0.006262,    -0.004048),
    "Cydr":    (0.0053,      0.004638,     0.003210),
    "Cl0":     (0.0,         -0.001353,    -0.001294),
    "Clbeta":  (-0.0017,     -0.0006493,   -0.001501),
    "Clp":     (-0.79,       -0.2445,      -0.79),
    "Clr":     (-0.211,      -0.05667,     -0.1456),
    "Cn0":     (0.0,         0.00006056,   0.00001651),
    "Cnbeta":  (0.00065,     0.00001744,   0.0001996),
    "Cndr":    (-0.00095,    -0.008738,    -0.001197),
    "ay_bias": (0.0,         -0.004829,    -0.003343),
    "tau":     (0.0,         0.0,          0.017),
}

# Table 4 of the seed: finite-element structural natural frequencies (Hz).
TABLE4 = {
    7: (0.559, "1st symmetric wing bending"),
    8: (0.677, "Tail-boom rotation"),
    9: (0.879, "1st asymmetric wing bending"),
    10: (1.134, "1st symmetric wing bending (fore aft)"),
    11: (1.183, "1st tail-boom bending (X-Y plane)"),
    12: (2.267, "1st tail-boom bending (X-Z plane)"),
    13: (2.336, "2nd symmetric wing bending"),
    14: (2.603, "2nd asymmetric wing bending"),
    15: (2.919, "1st wing asymmetric torsion"),
    16: (4.147, "3rd wing symmetric bending"),
}


@dataclass(frozen=True)
class Airframe:
    """Geometry, mass and trim."""
    span: float = 34.7            # b, m [seed T1]
    area: float = 31.0            # S, m^2 [seed T1]
    speed: float = 7.8            # V, design airspeed m/s [seed II, T1]
    mass: float = 110.0           # m, gross kg [seed II]
    Ix: float = 3920.0            # kg m^2, with apparent mass [seed T3, misprint fixed]
    Iy: float = 340.0             # kg m^2, with apparent mass [seed T3]
    Iz: float = 2910.0            # kg m^2, with apparent mass [seed T3]
    # Heave apparent mass: "the air in a cylinder of chord diameter and span length is
    # approximately twice the wing weight" [seed II] -> 2 x 22.3 kg.
    heave_apparent_mass: float = 44.6
    rho: float = 1.17             # kg/m^3 [estimate: Rogers Dry Lake ~700 m, dawn ~5 C]
    drag_area: float = 0.8        # CD*S, m^2 [seed T1] (gives ~230 W at 7.8 m/s)
    alpha0_deg: float = 2.0       # trim angle of attack at alpha0_speed [estimate]
    alpha0_speed: float = 7.8     # m/s; slower, the wing needs more lift coefficient
    #                               (Params.alpha_trim_deg), e.g. 5.3 deg at 6.7 m/s
    tail_gauge_to_rudder: float = 2.5   # l in the tail-side equation, m [estimate]
    tail_gauge_to_stab: float = 2.5     # tail_up lever arm, m [estimate]
    tail_weight_moment: float = 90.0    # N m per g of boom+tail weight at the gauge [estimate]
    wing_roll_share: float = 0.3        # wing rolling moment felt at one lift-wire gauge
    fore_aft_crosstalk: float = 1.0     # N m at the wing gauges per N of chordwise load
    wing_moment_1g: float = 1600.0      # spar bending at the lift wire in 1 g flight, N m
    #                                     [estimate: 25 N/m net load over 11.3 m outboard]

    @property
    def chord(self):
        return self.area / self.span

    @property
    def qbar(self):
        return 0.5 * self.rho * self.speed ** 2

    @property
    def CL(self):
        return self.mass * G / (self.qbar * self.area)

    @property
    def CD(self):
        return self.drag_area / self.area


@dataclass(frozen=True)
class Lateral:
    """Lateral-directional derivatives. Defaults: Table 6 'pEst with lag' [seed T6].

    beta and deflection derivatives per degree, rate derivatives per rad of pb/2V.
    """
    Cybeta: float = TABLE6["Cybeta"][2]
    Cyp: float = 0.0              # not estimated in the seed (fixed at 0 in pEst)
    Cyr: float = 0.0              # not estimated in the seed
    Cydr: float = TABLE6["Cydr"][2]
    Clbeta: float = TABLE6["Clbeta"][2]
    Clp: float = TABLE6["Clp"][2]
    # Table 6 prints -0.1456. The seed's text needs Clr > 0 in the usual convention
    # (yaw rate rolls the aircraft into the turn; adverse yaw rolls it against the
    # ailerons), and +0.1456 balances Clbeta in the Fig. 5 slipping turn at beta ~11 deg.
    Clr: float = -TABLE6["Clr"][2]
    Cldr: float = 0.0             # [estimate] fin roughly on the roll axis
    Cnbeta: float = TABLE6["Cnbeta"][2]
    Cnp: float = 0.0              # not estimated in the seed (held fixed in pEst)
    Cnr: float = -0.0511          # [tuned to Fig. 5] 3 deg rudder -> 3 deg/s turn
    Cndr: float = TABLE6["Cndr"][2]
    Clda: float = 0.00294         # per deg [tuned to Fig. 6]
    Cnda: float = -0.00147        # per deg, adverse [tuned to Fig. 6]
    Cy0: float = 0.0              # Table 6 biases absorb instrument offsets: 0 here
    Cl0: float = 0.0
    Cn0: float = 0.0
    tau_rudder: float = 0.14      # s, Wagner lag 3.3 c / 2U, c = 0.7 m [seed III]
    tau_aileron: float = 0.19     # s, same formula with the 0.89 m mean chord [estimate]
    tail_side_bias: float = 0.0   # N m [seed eq., value not given]


@dataclass(frozen=True)
class Longitudinal:
    """Longitudinal derivatives [estimate]: not given by the seed.

    Lifting line for AR 39.4, a 3.4 m^2 stabiliser 6 m behind the wing (all-moving,
    a_t = 4.5/rad), static margin 0.2 chord.
    """
    CLalpha: float = 6.0          # per rad, Helmbold for AR 39.4 plus tail
    CDalpha: float = 0.10         # per rad, induced: 2 CL CLalpha / (pi e AR)
    CLq: float = 8.0              # per rad of qc/2V, 2 a_t V_H
    CLde: float = 0.49            # per rad, a_t S_t / S
    Cmalpha: float = -1.2         # per rad, -static margin * CLalpha
    Cmalphadot: float = -4.3      # per rad of alpha_dot c/2V, Cmq * downwash slope
    Cmq: float = -44.0            # per rad of qc/2V, -2 a_t V_H l_t / c
    Cmde: float = -3.3            # per rad, -a_t V_H
    tau_elevator: float = 0.10    # s, Wagner lag for a 0.5 m stabiliser chord
    stab_area: float = 3.4        # m^2
    stab_lift_slope: float = 4.5  # per rad
    tail_arm: float = 6.0         # m, wing to stabiliser
    stab_chord: float = 0.5       # m (3.4 m^2 over a 6.8 m span)


@dataclass(frozen=True)
class Mode:
    """One structural mode: a damped second-order filter."""
    number: int                   # Table 4 mode number
    freq_hz: float
    zeta: float
    name: str


def _mode(n, zeta):
    return Mode(n, TABLE4[n][0], zeta, TABLE4[n][1])


# Damping [estimate], except the tail boom: "aerodynamic damping of 20 % of critical"
# [seed III]. Out-of-plane wing bending of so light a wing is heavily damped by the air
# (quasi-steady plunge damping alone exceeds critical for mode 7; unsteady lift and the
# apparent mass bring it down), fore-aft (chordwise) bending hardly at all.
DEFAULT_MODES = (
    _mode(7, 0.25), _mode(8, 0.10), _mode(9, 0.25), _mode(10, 0.04),
    _mode(11, 0.20), _mode(12, 0.20), _mode(13, 0.12), _mode(14, 0.12),
    _mode(15, 0.10), _mode(16, 0.08),
)


@dataclass(frozen=True)
class Atmosphere:
    """Dryden turbulence at 3.5 m altitude (MIL-F-8785C low-altitude scales)."""
    sigma_w: float = 0.10         # m/s, calm dawn air [estimate]
    sigma_uv: float = 0.20        # m/s, sigma_u/sigma_w ~ 2 at 11 ft (MIL-F-8785C)
    L_w: float = 3.5              # m, = altitude
    L_uv: float = 26.0            # m, h / (0.177 + 0.000823 h)^1.2, h in ft
    thermals: bool = False        # late-morning lakebed heating
    thermal_updraft: float = 0.8  # m/s peak [estimate]
    thermal_width: float = 40.0   # m, crossing takes ~5 s [estimate]
    thermal_spacing: float = 250.0  # m between thermals on average [estimate]
    thermal_sigma_w: float = 0.35   # m/s turbulence once the ground heats [estimate]
    # local vertical gusts that load the structure (wing bending, chordwise and tail
    # modes) beyond what the rigid body's averaged gusts do (atmosphere._local): a scale
    # on their intensity, 0 leaves them out. [estimate: sized, like the modal pickups, so
    # the bending modes stand as bumps in the gauges' spectra while the gyros' and
    # accelerometers' white-noise level grows by under ~15 %]
    local_gusts: float = 0.3


@dataclass(frozen=True)
class Pilot:
    """Pedalling: 21 kg of legs through 40 cm at ~2 Hz [seed II]."""
    powered: bool = False
    cadence_hz: float = 2.0       # [seed II]
    cadence_wander: float = 0.03  # relative, slow [estimate]
    # Each leg: 10.5 kg * 0.2 m * (4 pi)^2 = 330 N peak; the legs move in anti-phase so
    # the net heave force is their imbalance (~20 %) [estimate]; the couple gives roll.
    heave_force: float = 66.0     # N at the cadence
    heave_force_2: float = 25.0   # N at twice the cadence (crank kinematics)
    roll_moment: float = 25.0     # N m at the cadence
    pitch_moment: float = 12.0    # N m at twice the cadence
    thrust_ripple: float = 9.0    # N at twice the cadence (two power strokes per turn)
    # Between manoeuvres the pilot "establishes steady-state flight" [seed III]: a loose
    # wings-level / heading / attitude regulator, off (controls held) during manoeuvres.
    # Rudder (deg) per deg of bank, per deg/s of yaw rate, per deg of heading; elevator
    # (deg) per deg of pitch attitude and per deg/s of pitch rate [estimate].
    hold_phi: float = 1.5
    hold_r: float = 1.0
    hold_psi: float = 0.0     # heading is not held (it would undo every turn)
    hold_theta: float = 1.0
    hold_q: float = 0.1
    hands_off_after: float = 5.0  # s the response is left alone after the input ends: the
    #                               debrief judges it over 5 s (docs/REPORT.md) [estimate]
    # Before the input the pilot holds the controls still at trim for longer than the
    # debrief's 5 s trimmed lead-in (docs/REPORT.md), so every input starts from a steady
    # trim at any speed; the regulator eases out over `ease` before that and back in after
    # the hands-off time (a hand, not a switch) [estimate].
    settle_before: float = 6.0
    ease: float = 1.0


@dataclass(frozen=True)
class Params:
    airframe: Airframe = field(default_factory=Airframe)
    lateral: Lateral = field(default_factory=Lateral)
    longitudinal: Longitudinal = field(default_factory=Longitudinal)
    modes: tuple = DEFAULT_MODES
    atmosphere: Atmosphere = field(default_factory=Atmosphere)
    pilot: Pilot = field(default_factory=Pilot)
    # Tail-boom bending between rudder/elevator and the fuselage (one seed hypothesis
    # for the measured lag; the other, aerodynamic lag, is tau_rudder etc.).
    control_through_boom: bool = True

    @property
    def gamma0(self):
        """Trim flight-path angle: level when powered (thrust = drag), else the glide."""
        if self.pilot.powered:
            return 0.0
        return -math.atan(self.airframe.CD / self.airframe.CL)

    @property
    def alpha_trim_deg(self):
        """Trim angle of attack at the flight's speed: alpha0_deg at alpha0_speed, plus
        the extra lift coefficient another speed needs over the lift slope (CLalpha)."""
        af = self.airframe
        CL_ref = af.mass * G / (0.5 * af.rho * af.alpha0_speed ** 2 * af.area)
        return af.alpha0_deg + (af.CL - CL_ref) / self.longitudinal.CLalpha / DEG

    @property
    def theta0(self):
        return self.alpha_trim_deg * DEG + self.gamma0

    def mode(self, number):
        for m in self.modes:
            if m.number == number:
                return m
        raise KeyError(number)

    def with_(self, **groups):
        """Override fields by group: ``p.with_(lateral=dict(Cnbeta=0.00065))``."""
        new = {}
        for name, changes in groups.items():
            new[name] = replace(getattr(self, name), **changes)
        return replace(self, **new)

    def with_flat(self, overrides):
        """Override by the dotted names of ``flat()`` (the truth file's ``parameters``):
        ``p.with_flat({"lateral.Cnbeta": 0.0007, "control_through_boom": False})``.
        Values may be strings (from a command line); they are converted to the field's
        type. Unknown names raise ValueError."""
        known = flat(self)
        groups, top = {}, {}
        for name, value in overrides.items():
            if name not in known:
                raise ValueError(f"unknown flight-model parameter {name!r}")
            value = _convert(value, known[name], name)
            if "." in name:
                group, key = name.split(".", 1)
                groups.setdefault(group, {})[key] = value
            else:
                top[name] = value
        return replace(self.with_(**groups), **top)


def _convert(value, current, name):
    if not isinstance(value, str):
        return type(current)(value)
    text = value.strip().lower()
    if isinstance(current, bool):
        if text in ("true", "1", "yes", "on"):
            return True
        if text in ("false", "0", "no", "off"):
            return False
        raise ValueError(f"{name} takes true or false, not {value!r}")
    try:
        return type(current)(float(text)) if isinstance(current, float) else int(text)
    except ValueError:
        raise ValueError(f"{name} takes a number, not {value!r}") from None


def flat(obj, prefix=""):
    """Flatten a params dataclass into {dotted.name: number} (for the truth file)."""
    out = {}
    for f in fields(obj):
        v = getattr(obj, f.name)
        if hasattr(v, "__dataclass_fields__"):
            out.update(flat(v, prefix + f.name + "."))
        elif isinstance(v, (int, float, bool)):
            out[prefix + f.name] = v
    return out
