"""The flight-test manoeuvres of the seed's Table 5, and flights built from them.

Control inputs are deflections in degrees (elevator, rudder, aileron; positive rudder
trailing edge left, positive aileron rolls right). Inputs have a 0.1 s slew, as a pilot's
hand would give them. Each manoeuvre has a lead-in of trimmed flight, its own length and
a recovery; ``day`` chains them with 20 s of trimmed flight between and an event mark at
each manoeuvre's start.
"""

from dataclasses import dataclass, field, replace
import math

import numpy as np

SLEW = 0.1      # s
TURN_GAIN = 2.0  # deg rudder per deg/s of yaw-rate error in the steady turn [estimate]


def _ramp(t, t0, rise=SLEW):
    return np.clip((t - t0) / rise, 0.0, 1.0)


def pulse(t, t0, t1):
    return _ramp(t, t0) - _ramp(t, t1)


def doublet(t, t0, amp, half, cycles=1):
    """+amp for half a period, -amp for the other half, cycles times."""
    out = np.zeros_like(t)
    for c in range(cycles):
        s = t0 + 2 * half * c
        out += amp * (pulse(t, s, s + half) - pulse(t, s + half, s + 2 * half))
    return out


def sweep(t, t0, length, f0, f1, amp, taper=1.0):
    """Linear frequency sweep f0 -> f1 over length seconds, tapered at both ends."""
    tau = t - t0
    inside = (tau >= 0) & (tau <= length)
    phase = 2 * math.pi * (f0 * tau + (f1 - f0) * tau ** 2 / (2 * length))
    env = np.clip(np.minimum(tau, length - tau) / taper, 0.0, 1.0)
    return np.where(inside, amp * env * np.sin(phase), 0.0)


def log_sweep(t, t0, length, f0, f1, amp, taper=1.0):
    """Exponential frequency sweep f0 -> f1 over length seconds (as long at each octave:
    the low frequencies get whole periods), tapered at both ends."""
    tau = t - t0
    inside = (tau >= 0) & (tau <= length)
    k = math.log(f1 / f0) / length
    phase = 2 * math.pi * f0 * (np.exp(k * np.clip(tau, 0, length)) - 1) / k
    env = np.clip(np.minimum(tau, length - tau) / taper, 0.0, 1.0)
    return np.where(inside, amp * env * np.sin(phase), 0.0)


# which control(s) each kind of manoeuvre moves: column in (elevator, rudder, aileron)
COLUMNS = {"rudder-doublet": (1,), "elevator-doublet": (0,), "aileron-doublet": (2,),
           "rudder-sweep": (1,), "elevator-sweep": (0,), "steady-turn": (1,),
           "dutch-roll": (1, 2)}


@dataclass(frozen=True)
class Manoeuvre:
    """One input of the test card. ``name`` is its kind (the host's manoeuvre type with
    "-" for "_"; the truth file's /events/name); the shape: doublets of ``amp`` degrees,
    ``half`` seconds each way, ``cycles`` times; sweeps from f0 to f1 Hz over ``length``,
    linear or exponential (``log``)."""
    name: str
    length: float                 # s, from start to end of the inputs
    lead: float = 5.0             # s of trimmed flight before, when flown alone
    tail: float = 15.0            # s of recovery after, when flown alone
    description: str = ""
    track: tuple = ()             # flown closed loop: ((control, state, gain), ...)
    amp: float = 0.0              # deg (the steady turn: the rudder it settles at)
    half: float = 0.0             # s, a doublet's half period
    cycles: int = 1
    f0: float = 0.1               # Hz, sweeps
    f1: float = 3.0
    log: bool = False
    aileron_amp: float = None     # deg, the dutch roll's aileron (None: amp)
    aileron_after: float = 0.0    # s the dutch roll's aileron doublet starts after the
    #                               rudder's (the pilot's two hands; 0: in step, collinear)

    def inputs(self, t):
        """(n, 3) deflections in degrees (elevator, rudder, aileron) at t from start."""
        z = np.zeros((len(t), 3))
        if self.name.endswith("-sweep"):
            shape = log_sweep if self.log else sweep
            x = shape(t, 0.0, self.length, self.f0, self.f1, self.amp)
        elif self.name == "steady-turn":
            # rudder amp into the turn plus the pilot's yaw-rate tracking of amp deg/s:
            # total rudder = -amp + K (r - amp deg/s), the K r part is the feedback loop
            hold = np.clip(t / 2.0, 0, 1) - np.clip((t - self.length) / 2.0, 0, 1)
            x = hold * (-self.amp - TURN_GAIN * self.amp)
        elif self.name == "dutch-roll":
            z[:, 1] = doublet(t, 0.0, self.amp, self.half, cycles=self.cycles)
            amp = self.amp if self.aileron_amp is None else self.aileron_amp
            z[:, 2] = doublet(t, self.aileron_after, amp, self.half, cycles=self.cycles)
            return z
        else:
            x = doublet(t, 0.0, self.amp, self.half, cycles=self.cycles)
        for c in COLUMNS[self.name]:
            z[:, c] = x
        return z


MANOEUVRES = {m.name: m for m in (
    Manoeuvre("rudder-doublet", 5.0, amp=5.0, half=2.5,
              description="rudder doublet, 5 s, +-5 deg"),
    Manoeuvre("elevator-doublet", 0.5, amp=2.0, half=0.25,
              description="elevator doublet at 2 Hz, +-2 deg"),
    Manoeuvre("aileron-doublet", 8.0, amp=8.0, half=1.0, cycles=4,
              description="aileron doublets at 0.5 Hz for 8 s, +-8 deg (seed Fig. 6: 5 to "
              "13 s)"),
    Manoeuvre("rudder-sweep", 40.0, lead=10.0, amp=4.0,
              description="rudder sweep 0.1-3 Hz, +-4 deg"),
    Manoeuvre("elevator-sweep", 40.0, lead=10.0, amp=1.5,
              description="elevator sweep 0.1-3 Hz, +-1.5 deg"),
    Manoeuvre("steady-turn", 40.0, lead=4.0, amp=3.0, description="rudder-only turn from "
              "4 s (seed Fig. 5): the pilot holds 3 deg/s of right yaw rate with the rudder, "
              "which settles at 3 deg into the turn; 40 s", track=(("dr", "r", TURN_GAIN),)),
    Manoeuvre("dutch-roll", 1.0, amp=6.0, half=0.5, description="rudder and aileron "
              "doublet together at 1 Hz, +-6 deg"),
)}


@dataclass(frozen=True)
class Plan:
    """A whole flight: manoeuvres at start times, and the flight conditions."""
    name: str
    seconds: float
    items: tuple = ()             # (start time s, Manoeuvre)
    powered: bool = False
    thermals: bool = False
    description: str = ""
    marks: tuple = field(default=())
    axes: str = "lateral"         # the gyro and accelerometer mount it is flown with

    def inputs(self, t):
        z = np.zeros((len(t), 3))
        for t0, m in self.items:
            sel = (t >= t0 - 1.0) & (t <= t0 + m.length + 3.0)
            if sel.any():
                z[sel] += m.inputs(t[sel] - t0)
        return z

    def starts(self):
        return [t0 for t0, _ in self.items]


def _solo(m):
    return Plan(m.name, m.lead + m.length + m.tail, ((m.lead, m),),
                description=m.description)


def series(name, m, repeats=3, gap=20.0, lead=10.0, description="", **kw):
    """A flight of one manoeuvre flown `repeats` times, `gap` seconds of trimmed flight
    between the end of one and the next (the seed: "repeat the maneuver after having again
    established steady-state flight conditions"), an event mark at each start."""
    items = tuple((lead + k * (m.length + gap), m) for k in range(repeats))
    return Plan(name, items[-1][0] + m.length + gap, items, description=description, **kw)


def _day():
    order = ("rudder-doublet", "elevator-doublet", "aileron-doublet", "dutch-roll",
             "steady-turn", "rudder-sweep", "elevator-sweep", "rudder-doublet")
    t, items = 10.0, []
    for name in order:
        m = MANOEUVRES[name]
        items.append((t, m))
        t += m.length + 20.0
    return Plan("day", t, tuple(items), description="a morning's test card: "
                + ", ".join(order) + ", 20 s of trimmed flight between, event marks")


def _card():
    """Repeated manoeuvres for estimation and frequency responses, each flight in the mount
    its axes need. Sizes measured against the default turbulence (docs/FLIGHTMODEL.md,
    "Scenarios"): the card's own inputs leave the normal acceleration and the roll rate
    within a few times their white-noise level."""
    M = MANOEUVRES
    elevator = replace(M["elevator-doublet"], amp=6.0, half=0.6, length=1.2,
                       description="elevator doublet at 0.83 Hz (the short period), +-6 deg")
    aileron = replace(M["aileron-doublet"], amp=15.0, cycles=2, length=4.0,
                      description="aileron doublet at 0.5 Hz, +-15 deg, 2 cycles")
    dutch = replace(M["dutch-roll"], amp=8.0, aileron_amp=-12.0, half=1.0,
                    aileron_after=0.5, length=2.5, description="rudder +-8 deg and "
                    "aileron -+12 deg doublets at 0.5 Hz, coordinated (left rudder, left "
                    "aileron), the aileron 0.5 s after the rudder")
    sweeps = {c: (replace(M[f"{c}-sweep"], length=60.0, amp=a, log=True,
                          description=f"{c} sweep 0.1-3 Hz, exponential, 60 s, +-{a:g} deg"),
                  replace(M[f"{c}-sweep"], length=60.0, amp=a,
                          description=f"{c} sweep 0.1-3 Hz, linear, 60 s, +-{a:g} deg"))
              for c, a in (("rudder", 5.0), ("elevator", 1.5))}
    plans = [
        series("rudder-doublets", M["rudder-doublet"], description="three rudder doublets, "
               "+-5 deg, 5 s, 20 s of trim between"),
        series("elevator-doublets", elevator, axes="longitudinal", description="three "
               "elevator doublets at 0.83 Hz, +-6 deg, gyros in the longitudinal mount"),
        series("aileron-doublets", aileron, description="three aileron doublets at 0.5 Hz, "
               "+-15 deg, 2 cycles"),
        series("dutch-roll-doublets", dutch, description="three coordinated rudder and "
               "aileron doublets at 0.5 Hz, the aileron 0.5 s behind"),
    ]
    for c, axes in (("rudder", "lateral"), ("elevator", "longitudinal")):
        log, lin = sweeps[c]
        items = ((10.0, log), (10.0 + 60.0 + 20.0, lin))
        plans.append(Plan(f"{c}-sweeps", 10.0 + 2 * 60.0 + 20.0 + 20.0, items, axes=axes,
                          description=f"two {c} sweeps 0.1-3 Hz of 60 s, exponential then "
                          "linear, 20 s of trim between" + (", gyros in the longitudinal "
                                                            "mount" if axes != "lateral" else "")))
    return {p.name: p for p in plans}


PLANS = {name: _solo(m) for name, m in MANOEUVRES.items()}
PLANS["powered-cruise"] = Plan("powered-cruise", 300.0, powered=True,
                               description="trimmed powered flight, pedalling at ~2 Hz "
                               "(and its 4 Hz harmonic), five minutes: the structural "
                               "modes answer the turbulence")
PLANS["day"] = _day()
PLANS.update(_card())
ORDER = ("rudder-doublet", "elevator-doublet", "aileron-doublet", "rudder-sweep",
         "elevator-sweep", "steady-turn", "dutch-roll", "powered-cruise", "day",
         "rudder-doublets", "elevator-doublets", "aileron-doublets", "dutch-roll-doublets",
         "rudder-sweeps", "elevator-sweeps")
# not a flight: the ground calibration run on the rig (rig.py), a source of its own
CALIBRATION = "calibration"


def scenario_names():
    """The flights."""
    return list(ORDER)


def ground_scenario_names():
    """Recordings that are not flights (the rig's calibration run)."""
    return [CALIBRATION]


def plan(name):
    try:
        return PLANS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(ORDER)}") from None
