"""Signal sources: what the simulated logger's ADC reads.

A signal source has `n_channels`, `tick_hz` (200, the oversample rate) and
`next_ticks(n) -> numpy.ndarray` of shape `(n, n_channels)`, dtype `<i2`, 12-bit ADC
counts (0-4095) in the default channel table's order (docs/ARCHITECTURE.md). The server
writes `next_ticks(...).tobytes()` into the firmware's ADC FIFO.

`synthetic(seed, powered)` is a plausible, deterministic stand-in for the Light Eagle:
slow rigid-body motion, the structural modes of the seed's Table 4 as lightly damped
narrow-band responses to turbulence, the pilot's ~2 Hz pedalling in powered flight,
sensor noise and 12-bit quantisation. `get_source(name, seed)` returns it for
"synthetic" (and "synthetic-glide") and hands other names to `ledlmodel`
(`scenario_names()`, `scenario_source(name, seed)`); a source that has
`write_truth(path)` can record the true states behind its ticks (`ledl sim --truth`).
"""

import numpy as np

TICK_HZ = 200
N_CHANNELS = 16
DEFAULT_LOGGER_ID = 0x4C450001  # firmware/main_unix.py's, for a memory without a config
MID = 2048
FULL_SCALE = 4095
SYNTHETIC = ("synthetic", "synthetic-glide")

# Table 4 of the seed (Hz), and which channel groups each mode shows on.
MODES_HZ = (0.559, 0.677, 0.879, 1.134, 1.183, 2.267, 2.336, 2.603, 2.919, 4.147)
MODE_DAMPING = 0.03  # fraction of critical

# Channel order of the default table (firmware/ledlfw/config.py).
(RWING, LWING, TAIL_UP, TAIL_SIDE, GYRO1, GYRO2, ACCEL1, ACCEL2, ELEVATOR, RUDDER,
 AILERON, ALPHA, BETA, AIRSPEED, VREF, SPARE) = range(N_CHANNELS)

# Mode shapes as seen by each channel, counts rms of the mode's response.
# Symmetric wing modes bend both spars alike, asymmetric ones in opposition.
_MODE_GAIN = np.zeros((N_CHANNELS, len(MODES_HZ)))
_MODE_GAIN[RWING] = (60, 0, 40, 15, 0, 0, 25, 20, 10, 8)
_MODE_GAIN[LWING] = (60, 0, -40, 15, 0, 0, 25, -20, -10, 8)
_MODE_GAIN[TAIL_UP] = (8, 30, 0, 0, 0, 35, 5, 0, 0, 2)
_MODE_GAIN[TAIL_SIDE] = (0, 20, 5, 0, 40, 0, 0, 4, 3, 0)
_MODE_GAIN[GYRO1] = (0, 15, 6, 0, 10, 0, 0, 4, 4, 0)  # yaw rate
_MODE_GAIN[GYRO2] = (0, 0, 12, 0, 0, 0, 0, 6, 8, 1)  # roll rate
_MODE_GAIN[ACCEL1] = (0, 8, 4, 0, 12, 0, 0, 3, 2, 0)  # lateral
_MODE_GAIN[ACCEL2] = (25, 4, 0, 6, 0, 8, 12, 0, 0, 5)  # normal
_MODE_GAIN[ALPHA] = (10, 0, 0, 3, 0, 0, 4, 0, 2, 1)
_MODE_GAIN[BETA] = (0, 6, 2, 0, 4, 0, 0, 1, 1, 0)

# Pedalling (2 Hz, powered flight only): amplitude of the fundamental in counts.
PEDAL_HZ = 2.0
_PEDAL_GAIN = np.zeros(N_CHANNELS)
_PEDAL_GAIN[[RWING, LWING, TAIL_UP, TAIL_SIDE]] = (70, 70, 90, 30)
_PEDAL_GAIN[[GYRO1, GYRO2, ACCEL1, ACCEL2]] = (12, 15, 25, 60)
_PEDAL_GAIN[[ELEVATOR, RUDDER, AILERON, ALPHA, BETA, AIRSPEED]] = (6, 4, 4, 15, 8, 10)

# Scale factors of the rigid-body signals (counts per unit).
_COUNTS_PER_DEG_S = 40.0
_COUNTS_PER_G = 400.0
_COUNTS_PER_DEG = 30.0
_COUNTS_PER_M_S = 150.0
_VREF_COUNTS = round(2.5 / 3.3 * 4096)  # 2.5 V reference on a 3.3 V-referenced ADC

_NOISE_RMS = np.full(N_CHANNELS, 1.5)
_NOISE_RMS[[GYRO1, GYRO2, ACCEL1, ACCEL2]] = 3.0
_NOISE_RMS[[VREF, SPARE]] = (0.5, 4.0)

# Rigid-body motion: a few slow sinusoids per variable, (amplitude, Hz).
_SLOW = {
    "q": ((1.5, 0.04), (0.8, 0.11), (0.4, 0.23)),  # pitch rate, deg/s
    "p": ((1.0, 0.03), (0.6, 0.09), (0.3, 0.19)),  # roll rate, deg/s
    "r": ((2.0, 0.02), (0.8, 0.07), (0.4, 0.17)),  # yaw rate, deg/s
    "nz": ((0.04, 0.05), (0.02, 0.13), (0.01, 0.31)),  # load factor - 1, g
    "ny": ((0.02, 0.04), (0.01, 0.12)),  # lateral, g
    "alpha": ((1.0, 0.03), (0.5, 0.1)),  # deg about trim
    "beta": ((1.5, 0.02), (0.6, 0.08)),  # deg
    "v": ((0.3, 0.015), (0.15, 0.06)),  # m/s about 7.8
    "elev": ((1.5, 0.05), (0.5, 0.2)),  # deg
    "rud": ((2.0, 0.03), (0.8, 0.15)),  # deg
    "ail": ((1.5, 0.04), (0.6, 0.18)),  # deg
}


class SyntheticSource:
    """Deterministic synthetic ADC counts for the default 16-channel table.

    Everything is produced in blocks of one second (`tick_hz` ticks) from one seeded
    generator, so the samples depend only on the seed and the tick index, never on how
    many ticks each `next_ticks` call asks for.
    """

    n_channels = N_CHANNELS
    tick_hz = TICK_HZ

    def __init__(self, seed=0, powered=True):
        self.seed, self.powered = seed, powered
        self.rng = np.random.default_rng(seed)
        self.tick = 0  # ticks handed out so far
        self._generated = 0  # ticks generated so far
        self._buffer = np.zeros((0, N_CHANNELS), "<i2")
        self._phases = {k: self.rng.uniform(0, 2 * np.pi, len(v)) for k, v in _SLOW.items()}
        self._pedal_phase = self.rng.uniform(0, 2 * np.pi)
        self._mode_state = np.zeros(len(MODES_HZ), complex)
        dt = 1.0 / TICK_HZ
        w = 2 * np.pi * np.asarray(MODES_HZ)
        # a complex one-pole resonator per mode: z[n] = a z[n-1] + b e[n]
        self._mode_a = np.exp((-MODE_DAMPING * w + 1j * w) * dt)
        self._mode_b = np.sqrt(1 - np.abs(self._mode_a) ** 2)  # unit rms response

    def next_ticks(self, n):
        """The next n ticks, shape (n, 16), dtype '<i2'."""
        while len(self._buffer) < n:
            self._buffer = np.concatenate([self._buffer, self._block()])
        out, self._buffer = self._buffer[:n], self._buffer[n:]
        self.tick += n
        return out

    def _block(self):
        n = TICK_HZ
        t = (self._generated + np.arange(n)) / TICK_HZ
        self._generated += n
        draws = self.rng.standard_normal((n, len(MODES_HZ) * 2 + N_CHANNELS + 1))
        modes = self._modes(draws[:, :2 * len(MODES_HZ)])
        noise = draws[:, 2 * len(MODES_HZ):-1] * _NOISE_RMS
        x = self._rigid(t) + modes @ _MODE_GAIN.T + noise
        if self.powered:
            x += self._pedalling(t, draws[:, -1])[:, None] * _PEDAL_GAIN
        return np.clip(np.rint(x), 0, FULL_SCALE).astype("<i2")

    def _modes(self, e):
        """Narrow-band responses of the structural modes to white turbulence, (n, modes)."""
        drive = (e[:, 0::2] + 1j * e[:, 1::2]) / np.sqrt(2) * self._mode_b
        n = len(e)
        k = np.arange(n)[:, None]
        # exact block solution of z[k] = a z[k-1] + drive[k]: a^k (a z0 + sum a^-j drive[j])
        a_pow = self._mode_a ** k
        z = a_pow * (self._mode_state * self._mode_a + np.cumsum(drive / a_pow, axis=0))
        self._mode_state = z[-1]
        return z.real * np.sqrt(2)

    def _pedalling(self, t, e):
        """Crank-rate pedalling: 2 Hz with a slow wander and a second harmonic."""
        phase = 2 * np.pi * PEDAL_HZ * t + 0.3 * np.sin(2 * np.pi * 0.05 * t) + self._pedal_phase
        return np.sin(phase) + 0.35 * np.sin(2 * phase + 0.7) + 0.05 * e

    def _slow(self, name, t):
        return sum(a * np.sin(2 * np.pi * f * t + ph)
                   for (a, f), ph in zip(_SLOW[name], self._phases[name]))

    def _rigid(self, t):
        s = {k: self._slow(k, t) for k in _SLOW}
        x = np.empty((len(t), N_CHANNELS))
        wing_1g = 500.0  # spar bending in level flight (tip deflection > 1.4 m)
        x[:, RWING] = MID + wing_1g * (1 + s["nz"]) + 80 * s["p"] / 1.0
        x[:, LWING] = MID + wing_1g * (1 + s["nz"]) - 80 * s["p"] / 1.0
        x[:, TAIL_UP] = MID - 120 + 40 * s["elev"] + 20 * s["q"]
        x[:, TAIL_SIDE] = MID + 30 * s["rud"] + 40 * s["beta"]
        x[:, GYRO1] = MID + _COUNTS_PER_DEG_S * s["r"]
        x[:, GYRO2] = MID + _COUNTS_PER_DEG_S * s["p"]
        x[:, ACCEL1] = MID + _COUNTS_PER_G * s["ny"]
        x[:, ACCEL2] = MID + _COUNTS_PER_G * (1 + s["nz"])
        x[:, ELEVATOR] = MID + _COUNTS_PER_DEG * (-2 + s["elev"])
        x[:, RUDDER] = MID + _COUNTS_PER_DEG * s["rud"]
        x[:, AILERON] = MID + _COUNTS_PER_DEG * s["ail"]
        x[:, ALPHA] = MID + _COUNTS_PER_DEG * (4 + s["alpha"])
        x[:, BETA] = MID + _COUNTS_PER_DEG * s["beta"]
        x[:, AIRSPEED] = 600 + _COUNTS_PER_M_S * (7.8 + s["v"])
        x[:, VREF] = _VREF_COUNTS
        x[:, SPARE] = 12
        return x


def synthetic(seed=0, powered=True):
    """The plain synthetic source (powered: with 2 Hz pedalling)."""
    return SyntheticSource(seed, powered)


def _flightmodel():
    try:
        import ledlmodel as flightmodel
    except ModuleNotFoundError as e:
        if e.name != "ledlmodel":
            raise  # the flight model is there but broken: say so
        return None
    if hasattr(flightmodel, "scenario_source") and hasattr(flightmodel, "scenario_names"):
        return flightmodel
    return None


def scenario_names():
    """Every scenario `get_source` knows: the synthetic ones, then the flight model's."""
    model = _flightmodel()
    if model is None:
        return list(SYNTHETIC)
    ground = getattr(model, "ground_scenario_names", lambda: [])
    return list(SYNTHETIC) + list(model.scenario_names()) + list(ground())


def supports_truth(source):
    """Whether a source can write a truth file (the flight model's `write_truth(path)`:
    the true states behind every tick handed out so far)."""
    return callable(getattr(source, "write_truth", None))


def source_for(scenario, seed=0, seconds=None, logger_id=None, params=(), axes=None,
               start_time=None, rig_faults=()):
    """The signal source `ledl sim` (and `SimLogger`) flies for a scenario name.

    Flight-model scenarios use the logger's own sensors (drawn from its id, default
    DEFAULT_LOGGER_ID); seconds: the scenario's length (the first `--flight`); params:
    (NAME, VALUE) overrides by truth-file name (`--param`; `pilot.powered` flies any
    scenario powered or unpowered); axes: the gyro and accelerometer mount, "lateral",
    "longitudinal" or a dict (`--axes`); start_time and rig_faults: the calibration run.
    ValueError for options the scenario cannot take, KeyError for an unknown name."""
    if scenario in SYNTHETIC:
        for option, given in (("--param", params), ("--axes", axes)):
            if given:
                raise ValueError(f"{option} needs a flight-model scenario, not {scenario!r}")
        return get_source(scenario, seed)
    kw = {"logger_id": DEFAULT_LOGGER_ID if logger_id is None else logger_id}
    if seconds:
        kw["seconds"] = seconds
    if axes is not None:
        kw["axes"] = axes
    if scenario == "calibration":
        kw.update(start_time=start_time, faults=tuple(rig_faults))
    if params:
        model = _flightmodel()
        if model is None:
            raise ValueError("--param needs the flight model (ledlmodel), not installed")
        overrides = dict(params)
        kw["params"] = model.Params().with_flat(overrides)
        if "pilot.powered" in overrides:   # asked for: not the scenario's own condition
            kw["powered"] = kw["params"].pilot.powered
    return get_source(scenario, seed, **kw)


def source_axes(source):
    """{channel: body axis} of the inertial sensors a source flies with (the mount the
    logger's configuration must say), or None for sources that do not say."""
    while source is not None:
        axes = getattr(source, "axes", None)
        if isinstance(axes, dict):
            return dict(axes)
        source = getattr(source, "source", None)     # a wrapper (sensor faults)
    return None


def get_source(name="synthetic", seed=0, **kw):
    """The signal source for scenario `name`; KeyError if there is no such scenario.
    Keyword arguments go to the flight model's `scenario_source`."""
    if name in SYNTHETIC:
        return synthetic(seed, powered=(name == "synthetic"), **kw)
    model = _flightmodel()
    if model is None or name not in scenario_names():
        raise KeyError(f"unknown scenario {name!r}; known: {', '.join(scenario_names())}")
    return model.scenario_source(name, seed, **kw)
