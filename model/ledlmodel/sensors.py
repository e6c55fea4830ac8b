"""Sensors: physical quantities -> volts -> analog filter -> 12-bit ADC counts.

Per channel (default channel table order, docs/ARCHITECTURE.md) a gain (V per
engineering unit) and an offset (V at zero), white sensor noise, and a pickup of the
pedalling vibration. The ADC is 12-bit over 0..3.3 V (MCP3208 at 3.3 V); counts are
rounded and clipped to 0..4095, never wrapped. ``calibration(logger_id)`` gives each
channel's counts_per_unit and offset_counts: ``value = (counts - offset_counts) /
counts_per_unit``.

Each logger's parts (``parts(logger_id)``): the gains and offsets above are the
datasheets' nominal values; a real logger's sensors differ from them within the parts'
tolerances (``TOLERANCE``), and so does its ADC reference (the 3.3 V rail, +-1 %). A
simulated logger draws its own deviations from its logger id, so one logger always has
the same sensors and nominal values read measurably wrong on it; ``logger_id=None`` is an
ideal logger whose parts are exactly nominal. ``SensorConfig.adc_ref_drift_per_min``
lets the ADC reference drift during a flight (what ratiometric correction against the
2.5 V ``vref`` channel cancels).

Inertial sensors: two rate gyros and two accelerometers on rotatable mounts
[seed III]. Gyro 1 reads yaw or pitch (z or y), gyro 2 roll or pitch (x or y);
accelerometers any body axis. The default "lateral" configuration is the channel table's
(gyro1 z, gyro2 x, accel1 y, accel2 z); "longitudinal" is gyro1 y, gyro2 x, accel1 x,
accel2 z. The accelerometers sit up to 0.5 m from the centre of gravity and read the
specific force there, f_P = f_cg + w' x r_P (the centripetal term is second order); the
z axis reads the load factor, +1 g in trim. Body axes: x forward, y right, z down.

The analog filter (decision, for the lead to review)
-----------------------------------------------------
The seed's data system had one single-pole 5 Hz filter in front of an ADC sampling at
20 Hz. ledl's firmware reproduces that response digitally: it oversamples at 200 Hz and
applies a single-pole 5 Hz filter before decimating to 20 Hz. A further *5 Hz* analog
pole here would make the recorded response two 5 Hz poles (-6 dB and -86 deg at 5 Hz,
61 ms of low-frequency delay instead of 30 ms), which is not the seed's system. So the
analog filter in front of the simulated ADC is the anti-alias filter the 200 Hz
oversampling needs, single-pole at ``ANALOG_CUTOFF_HZ = 50`` Hz (configurable;
``analog_cutoff_hz=5.0`` gives the issue's literal reading). Responses (firmware filter
y += (x - y) * 37/256 at 200 Hz, firmware/ledlfw/filter.py):

            firmware alone     50 Hz analog + firmware    seed: one analog 5 Hz pole
    1 Hz    -0.17 dB -10.4 deg    -0.17 dB -11.6 deg          -0.17 dB -11.3 deg
    2 Hz    -0.64 dB -20.0 deg    -0.65 dB -22.3 deg          -0.64 dB -21.8 deg
    5 Hz    -3.00 dB -40.6 deg    -3.04 dB -46.3 deg          -3.01 dB -45.0 deg
    delay   29.6 ms               32.8 ms                     31.8 ms

So with the 50 Hz anti-alias pole the logged response is within 0.05 dB and 1.3 deg of
the seed's single 5 Hz analog pole up to 5 Hz (a literal 5 Hz analog pole here would
double it: -6 dB, -86 deg at 5 Hz). The filter is simulated exactly for inputs held over
each 5 ms tick (the ADC samples the filter output at the end of the tick).
"""

from dataclasses import dataclass, field
import math

import numpy as np

from .linsys import Stepper
from .params import R

TICK_HZ = 200                  # the ADC's oversample rate, Hz (the firmware's 20 Hz x 10)
SEGMENT = 4000                 # ticks every source generates at a time (20 s), whatever
#                                block sizes are read, so a seed gives the same ticks
ANALOG_CUTOFF_HZ = 50.0
VREF = 3.3
FULL = 4096
ADC_NOISE_LSB = 0.5

# name: (units, V per unit, V at zero, noise rms in units, pedal pickup in units)
CHANNELS = {
    "rwing":     ("N m",   0.0008, 0.45,  3.0,   4.0),
    "lwing":     ("N m",   0.0008, 0.45,  3.0,   4.0),
    "tail_up":   ("N m",   0.0050, 1.65,  0.8,   3.0),
    "tail_side": ("N m",   0.0050, 1.65,  0.8,   1.5),
    "gyro1":     ("deg/s", 0.0500, 1.65,  0.15,  0.3),
    "gyro2":     ("deg/s", 0.0500, 1.65,  0.25,  0.3),  # the seed's noisy roll gyro
    "accel1":    ("g",     0.8000, 1.65,  0.004, 0.01),
    "accel2":    ("g",     0.8000, 1.65,  0.004, 0.01),
    "elevator":  ("deg",   0.0750, 1.65,  0.03,  0.05),
    "rudder":    ("deg",   0.0750, 1.65,  0.03,  0.05),
    "aileron":   ("deg",   0.0750, 1.65,  0.03,  0.05),
    "alpha":     ("deg",   0.1000, 1.15,  0.10,  0.15),
    "beta":      ("deg",   0.0500, 1.65,  0.10,  0.15),
    "airspeed":  ("m/s",   0.2000, 0.10,  0.03,  0.03),
    "vref":      ("V",     1.0000, 0.00,  0.0005, 0.0),
    "spare":     ("V",     1.0000, 0.00,  0.002, 0.0),
}
NAMES = tuple(CHANNELS)

# the parts' tolerances: name: (gain, fraction; offset, V), uniform within +-these
TOLERANCE = {
    "rwing": (0.05, 0.030), "lwing": (0.05, 0.030),         # strain bridge + amplifier
    "tail_up": (0.05, 0.030), "tail_side": (0.05, 0.030),
    "gyro1": (0.05, 0.040), "gyro2": (0.05, 0.040),         # rate gyro sensitivity, null
    "accel1": (0.04, 0.040), "accel2": (0.04, 0.040),       # accelerometer, zero-g
    "elevator": (0.06, 0.060), "rudder": (0.06, 0.060),     # pots and their linkages
    "aileron": (0.06, 0.060),
    "alpha": (0.04, 0.050), "beta": (0.04, 0.050),          # vane pots
    "airspeed": (0.03, 0.020),                              # differential pressure sensor
    "vref": (0.002, 0.0),                                   # 2.5 V reference, 0.2 %
    "spare": (0.0, 0.0),                                    # the ADC input itself
}
ADC_REF_TOLERANCE = 0.01           # the 3.3 V rail the ADC references, +-1 %

AXES = {
    "lateral": {"gyro1": "z", "gyro2": "x", "accel1": "y", "accel2": "z"},
    "longitudinal": {"gyro1": "y", "gyro2": "x", "accel1": "x", "accel2": "z"},
}
ALLOWED = {"gyro1": "zy", "gyro2": "xy", "accel1": "xyz", "accel2": "xyz"}


@dataclass
class SensorConfig:
    axes: dict = field(default_factory=lambda: dict(AXES["lateral"]))
    # accelerometer positions relative to the CG, m (body axes): behind and above it,
    # on the tube behind the pilot's seat [estimate, within the seed's 0.5 m]
    accel_pos: dict = field(default_factory=lambda: {
        "accel1": (-0.25, 0.05, -0.35), "accel2": (-0.25, -0.05, -0.35)})
    vane_arm: float = 1.5          # alpha/beta vanes this far ahead of the CG, m
    accel_y_bias_g: float = -0.003343   # Table 6 "a_y bias" (pEst with lag)
    analog_cutoff_hz: float = ANALOG_CUTOFF_HZ
    noise: bool = True
    adc_ref_drift_per_min: float = 0.0   # fractional change of the ADC reference per minute


def resolve_axes(axes):
    """None, a preset name, or a dict of overrides -> a full, checked axes dict."""
    if axes is None:
        axes = "lateral"
    out = dict(AXES[axes]) if isinstance(axes, str) else {**AXES["lateral"], **axes}
    for ch, ax in out.items():
        if ch not in ALLOWED or ax not in ALLOWED[ch]:
            raise ValueError(f"{ch} cannot be mounted on axis {ax!r}")
    return out


@dataclass(frozen=True)
class Parts:
    """One logger's sensors: gain (V per unit) and offset (V) per channel, ADC reference."""
    gain: np.ndarray
    offset: np.ndarray
    adc_ref: float


def parts(logger_id=None):
    """The sensors of the logger with this id (None: exactly nominal)."""
    c = np.array([CHANNELS[n][1:3] for n in NAMES])
    gain, offset = c[:, 0].copy(), c[:, 1].copy()
    if logger_id is None:
        return Parts(gain, offset, VREF)
    rng = np.random.default_rng([int(logger_id), 12])
    tol = np.array([TOLERANCE[n] for n in NAMES])
    gain *= 1 + rng.uniform(-1, 1, len(NAMES)) * tol[:, 0]
    offset += rng.uniform(-1, 1, len(NAMES)) * tol[:, 1]
    return Parts(gain, offset, VREF * (1 + rng.uniform(-1, 1) * ADC_REF_TOLERANCE))


def calibration(logger_id=None):
    """name -> dict(units, counts_per_unit, offset_counts) of that logger's sensors
    (the model's units: "g" here is standard gravity)."""
    pt = parts(logger_id)
    k = FULL / pt.adc_ref
    return {n: {"units": CHANNELS[n][0], "counts_per_unit": float(pt.gain[i] * k),
                "offset_counts": float(pt.offset[i] * k)} for i, n in enumerate(NAMES)}


def engineering(sig, P, cfg):
    """Noise-free channel values in engineering units, shape (n, 16)."""
    af = P.airframe
    n = len(sig["p"])
    out = np.empty((n, len(NAMES)))
    rates = {"x": sig["p"], "y": sig["q"], "z": sig["r"]}
    col = NAMES.index
    m1g = af.wing_moment_1g
    out[:, col("rwing")] = m1g + sig["wing_sym"] + sig["wing_asym"]
    out[:, col("lwing")] = m1g + sig["wing_sym"] - sig["wing_asym"]
    out[:, col("tail_up")] = -af.tail_weight_moment + sig["tail_up"]
    out[:, col("tail_side")] = sig["tail_side"] + P.lateral.tail_side_bias
    for g in ("gyro1", "gyro2"):
        out[:, col(g)] = rates[cfg.axes[g]] * R
    for a in ("accel1", "accel2"):
        out[:, col(a)] = _accel(sig, cfg.axes[a], cfg.accel_pos[a], cfg)
    out[:, col("elevator")] = sig["de"] * R
    out[:, col("rudder")] = sig["dr"] * R
    out[:, col("aileron")] = sig["da"] * R
    V = af.speed
    out[:, col("alpha")] = P.alpha_trim_deg + (sig["alpha_air"] - sig["q"] * cfg.vane_arm / V) * R
    out[:, col("beta")] = (sig["beta_air"] + sig["r"] * cfg.vane_arm / V) * R
    out[:, col("airspeed")] = V + sig["u_air"]
    out[:, col("vref")] = 2.5
    out[:, col("spare")] = VREF / 2
    return out


def _accel(sig, axis, pos, cfg):
    """Specific force (g) along a body axis at pos; z reads load factor (+1 in trim)."""
    x, y, z = pos
    if math.hypot(x, y, z) > 0.5 + 1e-9:
        raise ValueError("accelerometers are within 0.5 m of the CG [seed III]")
    pd, qd, rd = sig["pdot"], sig["qdot"], sig["rdot"]
    g = 9.81
    if axis == "x":
        return (sig["fx"] + qd * z - rd * y) / g
    if axis == "y":
        return (sig["fy"] + rd * x - pd * z) / g + cfg.accel_y_bias_g
    # z down in body axes: a_z = -(f_z) reads +1 g in trim
    return 1.0 + (sig["fz_up"] - (pd * y - qd * x)) / g


class Converter:
    """Streaming volts -> filter -> counts, with the analog filter's state carried."""

    def __init__(self, cfg, dt, rng, logger_id=None, reversed_channels=()):
        self.cfg, self.dt, self.rng = cfg, dt, rng
        c = np.array([CHANNELS[n][3:] for n in NAMES])
        self.noise_u, self.pickup_u = c.T
        pt = parts(logger_id)
        self.gain, self.offset, self.adc_ref = pt.gain.copy(), pt.offset, pt.adc_ref
        for n in reversed_channels:          # wired the wrong way round (a fault)
            self.gain[NAMES.index(n)] *= -1
        self.a = math.exp(-2 * math.pi * cfg.analog_cutoff_hz * dt)
        # white noise before the filter sized to give noise_u rms after it
        self.pre = math.sqrt((1 + self.a) / (1 - self.a))
        self.y = None
        k = len(NAMES)
        self._step = Stepper([np.eye(k) * self.a], np.eye(k) * (1 - self.a))
        self.pick_phase = np.random.default_rng([0, 5]).uniform(0, 2 * np.pi, len(NAMES))

    def volts(self, eng, crank=None):
        v = self.offset + self.gain * eng
        if self.cfg.noise:
            v = v + self.rng.standard_normal(eng.shape) * (self.noise_u * self.gain * self.pre)
        if crank is not None:
            v = v + self.gain * self.pickup_u * np.sin(crank[:, None] + self.pick_phase)
        return v

    def counts(self, volts, t=None):
        """Filter (exact, inputs held per tick), add ADC noise, quantise, clip.
        t: the ticks' times (s), for a drifting ADC reference."""
        a = self.a
        if self.y is None:
            self.y = volts[0].copy()
        X, self.y = self._step.run(self.y, volts)
        filtered = X * a + volts * (1 - a)        # sample at the end of each tick
        ref = self.adc_ref
        if self.cfg.adc_ref_drift_per_min and t is not None:
            ref = ref * (1 + self.cfg.adc_ref_drift_per_min * np.asarray(t)[:, None] / 60)
        c = filtered * (FULL / ref)
        if self.cfg.noise:
            c = c + self.rng.standard_normal(c.shape) * ADC_NOISE_LSB
        return np.clip(np.rint(c), 0, FULL - 1).astype("<i2")
