"""The Light Eagle on the ground before a flight: every sensor at rest, and a ground
crew that moves the controls through their range.

`GroundSource(seed, crew=True)` is a signal source (docs/ARCHITECTURE.md, "Signal
sources") in the default channel table's order: each channel at its rest level (ADC
counts) with its sensor noise, nothing flying. With `crew`, the controls are moved one
after the other, over and over: rudder full left then full right, elevator up then
down, aileron left then right (CREW_ORDER), each from centre, held at each end, back to
centre, with a pause between controls — what `ledl preflight` asks for, so an
unattended preflight can complete its guided checks. Signs follow docs/FLIGHTMODEL.md:
positive rudder is trailing edge left, positive elevator nose down, positive aileron
rolls right; a sensor's counts grow with the positive deflection.
"""
import numpy as np

from ledlsim import signals as sig


# Rest levels on the ground (counts): 1 g on the normal accelerometer, the spars
# carrying the wings on their lift wires, the vanes and the airspeed at zero.
REST = np.full(sig.N_CHANNELS, float(sig.MID))
REST[[sig.RWING, sig.LWING]] = sig.MID + 180
REST[sig.TAIL_UP] = sig.MID - 120
REST[sig.ACCEL2] = sig.MID + 400  # +1 g
REST[sig.ELEVATOR] = sig.MID - 40
REST[sig.ALPHA] = sig.MID - 350  # the vane hangs nose down
REST[sig.AIRSPEED] = 600
REST[sig.VREF] = 3103.4  # 2.5 V of 3.3 V: 3103.0; a real one falls between two counts
REST[sig.SPARE] = 12

NOISE_RMS = np.full(sig.N_CHANNELS, 1.5)  # as the synthetic source's sensors
NOISE_RMS[[sig.GYRO1, sig.GYRO2, sig.ACCEL1, sig.ACCEL2]] = 3.0
NOISE_RMS[[sig.VREF, sig.SPARE]] = (0.5, 4.0)

# (channel, counts of the first command from centre, of the second): "rudder full left"
# is positive (trailing edge left), "elevator up" negative, "aileron left" negative.
CREW_ORDER = (("rudder", sig.RUDDER, +900, -900),
              ("elevator", sig.ELEVATOR, -700, +700),
              ("aileron", sig.AILERON, -700, +700))

# One control's movement: (seconds, target as a fraction: 0 centre, 1 first end,
# -1 the other end), ramps between targets.
_PROFILE = ((1.5, 0), (1.0, 1), (1.0, 1), (2.0, -1), (1.0, -1), (1.0, 0), (1.5, 0))


def _profile_knots():
    t, knots = 0.0, [(0.0, 0.0)]
    for seconds, target in _PROFILE:
        t += seconds
        knots.append((t, float(target)))
    return np.array(knots)


_KNOTS = _profile_knots()
CONTROL_PERIOD_S = float(_KNOTS[-1, 0])  # 9 s per control
CYCLE_S = CONTROL_PERIOD_S * len(CREW_ORDER)  # then the first again


def crew_deflections(t):
    """(len(t), sig.N_CHANNELS) counts added to the rest levels by the crew at times t (s)."""
    t = np.asarray(t, float)
    out = np.zeros((len(t), sig.N_CHANNELS))
    phase = np.mod(t, CYCLE_S)
    which = (phase // CONTROL_PERIOD_S).astype(int)
    local = phase - which * CONTROL_PERIOD_S
    shape = np.interp(local, _KNOTS[:, 0], _KNOTS[:, 1])
    for k, (_name, ch, first, second) in enumerate(CREW_ORDER):
        on = which == k
        out[on, ch] = np.where(shape[on] >= 0, shape[on] * first, -shape[on] * second)
    return out


class GroundSource:
    """Sensors at rest on the ground, with an optional ground crew moving the controls.

    Generated in one-second blocks from one seeded generator, so samples depend only on
    the seed and the tick index."""

    n_channels = sig.N_CHANNELS
    tick_hz = sig.TICK_HZ

    def __init__(self, seed=0, crew=True):
        self.seed, self.crew = seed, crew
        self.rng = np.random.default_rng(seed)
        self.tick = 0
        self._generated = 0
        self._buffer = np.zeros((0, sig.N_CHANNELS), "<i2")
        # each logger's sensors sit a little off nominal at rest (zero offsets)
        sensors = ~np.isin(np.arange(sig.N_CHANNELS), (sig.VREF, sig.SPARE))
        self.rest = REST + self.rng.normal(0, 6, sig.N_CHANNELS) * sensors
        self._breeze_phase = self.rng.uniform(0, 2 * np.pi, sig.N_CHANNELS)

    def next_ticks(self, n):
        while len(self._buffer) < n:
            self._buffer = np.concatenate([self._buffer, self._block()])
        out, self._buffer = self._buffer[:n], self._buffer[n:]
        self.tick += n
        return out

    def _block(self):
        n = sig.TICK_HZ
        t = (self._generated + np.arange(n)) / sig.TICK_HZ
        self._generated += n
        x = self.rest + self.rng.standard_normal((n, sig.N_CHANNELS)) * NOISE_RMS
        # a light breeze stirs the vanes and the pitot a little (slow, a count)
        breeze = np.sin(2 * np.pi * 0.07 * t[:, None] + self._breeze_phase)
        x[:, [sig.ALPHA, sig.BETA, sig.AIRSPEED]] += 1.0 * breeze[:, [sig.ALPHA, sig.BETA,
                                                                    sig.AIRSPEED]]
        if self.crew:
            x += crew_deflections(t)
        return np.clip(np.rint(x), 0, sig.FULL_SCALE).astype("<i2")


# The default channel table's names (docs/ARCHITECTURE.md), the sources' column order.
CHANNEL_NAMES = ("rwing", "lwing", "tail_up", "tail_side", "gyro1", "gyro2", "accel1",
                 "accel2", "elevator", "rudder", "aileron", "alpha", "beta", "airspeed",
                 "vref", "spare")


def source_from_args(args):
    """The signal source `ledl sim --ground-crew` / `--sensor-fault` asks for, or None
    (then SimLogger picks the scenario's source as before)."""
    from ledlsim import sensorfaults

    faults = [sensorfaults.parse(text, CHANNEL_NAMES) for text in args.sensor_fault]
    if not args.ground_crew and not faults:
        return None
    if args.ground_crew:
        source = GroundSource(args.seed, crew=True)
    else:                          # as SimLogger does: the scenario's own source
        source = sig.source_for(args.scenario, args.seed,
                                seconds=args.flight[0] if args.flight else None,
                                logger_id=args.logger_id, params=args.param,
                                axes=getattr(args, "axes", None),
                                start_time=args.start_time, rig_faults=args.rig_fault)
    return sensorfaults.FaultySource(source, faults, args.seed) if faults else source


def firmware_args(args):
    """The firmware's extra command line for `ledl sim`: --firmware-arg ... and the
    battery voltage the board is to report (--battery-mv)."""
    extra = list(args.firmware_arg)
    if getattr(args, "battery_mv", None) is not None:
        extra += ["--battery-mv", str(args.battery_mv)]
    return extra


def add_arguments(p):
    """`ledl sim`'s options for the ground (server.build_parser calls this)."""
    p.add_argument("--ground-crew", action="store_true",
                   help="the aircraft on the ground, at rest, with a ground crew moving the "
                   "controls through their range one after the other, over and over "
                   "(ledlsim.ground; for an unattended `ledl preflight`)")
    p.add_argument("--battery-mv", type=int, metavar="MV",
                   help="the board reports this battery voltage (mV) in LIVE; e.g. 3300 for "
                   "a low battery (default: the unix board measures none)")
    p.add_argument("--sensor-fault", action="append", default=[], metavar="CHANNEL:KIND",
                   help="inject a sensor fault, KIND one of stuck, floating, saturated, "
                   "noisy, reversed, drift (ledlsim.sensorfaults; repeatable)")
