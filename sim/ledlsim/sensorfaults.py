"""Sensor faults injected into a signal source's ADC counts (`ledl sim --sensor-fault
CHANNEL:KIND`), for showing that each pre-flight check catches the fault it is for.

`FaultySource(source, faults, seed)` wraps any signal source; `parse(text, names)`
reads "rudder:reversed". Every fault starts at the first tick and acts on one channel:

| kind      | what the ADC reads                                                      |
|-----------|-------------------------------------------------------------------------|
| stuck     | the channel's first value, for ever (a frozen sensor or ADC input)     |
| floating  | a disconnected input: wanders about its last value (±150 counts, ~2 s) |
|           | with 20 counts rms of pick-up                                           |
| saturated | the top rail, 4095 (a shorted or overloaded sensor)                     |
| noisy     | 25 counts rms of extra white noise (a bad ground, a loose connector)    |
| reversed  | 4095 - x (a potentiometer wired the wrong way round)                    |
| drift     | a level walking away at 5 counts/s (a drifting reference or bridge)     |
"""
from dataclasses import dataclass

import numpy as np

from .signals import FULL_SCALE

KINDS = ("stuck", "floating", "saturated", "noisy", "reversed", "drift")
DRIFT_COUNTS_S = 5.0
NOISY_RMS = 25.0
FLOAT_RMS, FLOAT_TAU_S, FLOAT_PICKUP = 150.0, 2.0, 20.0


@dataclass(frozen=True)
class SensorFault:
    channel: int
    kind: str
    name: str = ""


def parse(text, names):
    """'CHANNEL:KIND' (a channel name of `names` or its index) -> SensorFault."""
    chan, sep, kind = text.partition(":")
    if not sep or kind not in KINDS:
        raise ValueError(f"sensor fault {text!r}: want CHANNEL:KIND, KIND one of "
                         f"{', '.join(KINDS)}")
    if chan in names:
        return SensorFault(list(names).index(chan), kind, chan)
    try:
        i = int(chan)
    except ValueError:
        raise ValueError(f"sensor fault {text!r}: no channel {chan!r} "
                         f"(channels: {', '.join(names)})") from None
    if not 0 <= i < len(names):
        raise ValueError(f"sensor fault {text!r}: channel index out of range")
    return SensorFault(i, kind, names[i])


class FaultySource:
    """A signal source with sensor faults applied to its ticks."""

    def __init__(self, source, faults, seed=0):
        self.source = source
        self.faults = list(faults)
        self.n_channels = source.n_channels
        self.tick_hz = source.tick_hz
        self.rng = np.random.default_rng(seed + 7919)
        self.tick = 0
        self._held = {}  # channel -> the value a stuck channel keeps
        self._float = {}  # channel -> (centre, wander state)
        for name in ("event_marks", "write_truth"):
            if hasattr(source, name):
                setattr(self, name, getattr(source, name))

    def next_ticks(self, n):
        raw = self.source.next_ticks(n)
        if not len(raw) or not self.faults:
            self.tick += len(raw)
            return raw
        x = raw.astype(float)
        t = (self.tick + np.arange(len(x))) / self.tick_hz
        for fault in self.faults:
            c = fault.channel
            getattr(self, "_" + fault.kind)(x, c, t)
        self.tick += len(raw)
        return np.clip(np.rint(x), 0, FULL_SCALE).astype("<i2")

    def _stuck(self, x, c, t):
        x[:, c] = self._held.setdefault(c, x[0, c])

    def _floating(self, x, c, t):
        centre, z = self._float.get(c, (x[0, c], 0.0))
        a = np.exp(-1.0 / (self.tick_hz * FLOAT_TAU_S))
        e = self.rng.standard_normal(len(x)) * FLOAT_RMS * np.sqrt(1 - a * a)
        walk = np.empty(len(x))
        for i, ei in enumerate(e):  # an Ornstein-Uhlenbeck wander about the last value
            z = a * z + ei
            walk[i] = z
        self._float[c] = (centre, z)
        x[:, c] = centre + walk + self.rng.standard_normal(len(x)) * FLOAT_PICKUP

    def _saturated(self, x, c, t):
        x[:, c] = FULL_SCALE

    def _noisy(self, x, c, t):
        x[:, c] += self.rng.standard_normal(len(x)) * NOISY_RMS

    def _reversed(self, x, c, t):
        x[:, c] = FULL_SCALE - x[:, c]

    def _drift(self, x, c, t):
        x[:, c] += DRIFT_COUNTS_S * t
