"""The flight-test manoeuvres of the seed's Table 5, and flights built from them.

Control inputs are deflections in degrees (elevator, rudder, aileron; positive rudder
trailing edge left, positive aileron rolls right). Inputs have a 0.1 s slew, as a pilot's
hand would give them. Each manoeuvre has a lead-in of trimmed flight, its own length and
a recovery; ``day`` chains them with 20 s of trimmed flight between and an event mark at
each manoeuvre's start.
"""

from dataclasses import dataclass, field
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


@dataclass(frozen=True)
class Manoeuvre:
    name: str
    length: float                 # s, from start to end of the inputs
    lead: float = 5.0             # s of trimmed flight before, when flown alone
    tail: float = 15.0            # s of recovery after, when flown alone
    description: str = ""
    track: tuple = ()             # flown closed loop: ((control, state, gain), ...)

    def inputs(self, t):
        """(n, 3) deflections in degrees (elevator, rudder, aileron) at t from start."""
        z = np.zeros((len(t), 3))
        n = self.name
        if n == "rudder-doublet":
            z[:, 1] = doublet(t, 0.0, 5.0, 2.5)
        elif n == "elevator-doublet":
            z[:, 0] = doublet(t, 0.0, 2.0, 0.25)
        elif n == "aileron-doublet":
            z[:, 2] = doublet(t, 0.0, 8.0, 1.0, cycles=4)
        elif n == "rudder-sweep":
            z[:, 1] = sweep(t, 0.0, self.length, 0.1, 3.0, 4.0)
        elif n == "elevator-sweep":
            z[:, 0] = sweep(t, 0.0, self.length, 0.1, 3.0, 1.5)
        elif n == "steady-turn":
            # rudder 3 deg into the turn plus the pilot's yaw-rate tracking of 3 deg/s:
            # total rudder = -3 + K (r - 3 deg/s), the K r part is the feedback loop
            hold = np.clip(t / 2.0, 0, 1) - np.clip((t - self.length) / 2.0, 0, 1)
            z[:, 1] = hold * (-3.0 - TURN_GAIN * 3.0)
        elif n == "dutch-roll":
            z[:, 1] = doublet(t, 0.0, 6.0, 0.5)
            z[:, 2] = doublet(t, 0.0, 6.0, 0.5)
        return z


MANOEUVRES = {m.name: m for m in (
    Manoeuvre("rudder-doublet", 5.0, description="rudder doublet, 5 s, +-5 deg"),
    Manoeuvre("elevator-doublet", 0.5, description="elevator doublet at 2 Hz, +-2 deg"),
    Manoeuvre("aileron-doublet", 8.0, description="aileron doublets at 0.5 Hz for 8 s, "
              "+-8 deg (seed Fig. 6: 5 to 13 s)"),
    Manoeuvre("rudder-sweep", 40.0, lead=10.0, description="rudder sweep 0.1-3 Hz, +-4 deg"),
    Manoeuvre("elevator-sweep", 40.0, lead=10.0,
              description="elevator sweep 0.1-3 Hz, +-1.5 deg"),
    Manoeuvre("steady-turn", 40.0, lead=4.0, description="rudder-only turn from 4 s (seed "
              "Fig. 5): the pilot holds 3 deg/s of right yaw rate with the rudder, which "
              "settles at 3 deg into the turn; 40 s", track=(("dr", "r", TURN_GAIN),)),
    Manoeuvre("dutch-roll", 1.0, description="rudder and aileron doublet together at "
              "1 Hz, +-6 deg"),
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


PLANS = {name: _solo(m) for name, m in MANOEUVRES.items()}
PLANS["powered-cruise"] = Plan("powered-cruise", 120.0, powered=True,
                               description="trimmed powered flight, pedalling at ~2 Hz")
PLANS["day"] = _day()
ORDER = ("rudder-doublet", "elevator-doublet", "aileron-doublet", "rudder-sweep",
         "elevator-sweep", "steady-turn", "dutch-roll", "powered-cruise", "day")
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
