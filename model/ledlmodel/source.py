"""The streaming signal source the simulator server reads ADC ticks from.

A flight is generated in fixed segments of ``SEGMENT`` ticks, whatever block sizes the
caller asks for, so the same seed gives the same ticks however they are read. Each
segment: scenario inputs (zero after the scenario's end: trimmed flight goes on),
gust noise, thermals and pedalling -> one exact discrete-time run of the linear model,
carrying its state -> sensor values -> analog filter -> counts.
"""

import numpy as np

from . import atmosphere, pilot, sensors, truth
from .linsys import Stepper
from .model import CONTROLS, Model
from .params import DEG, Params
from .rig import calibration_source
from .scenarios import CALIBRATION, Plan, plan as get_plan
from .sensors import SEGMENT, TICK_HZ

BLOCK = 20                       # ticks per lifted step (0.1 s), divides SEGMENT
MAX_TRUTH_SECONDS = 3600.0       # truth is kept for the first hour (~230 MB)


class FlightSource:
    n_channels = 16
    tick_hz = TICK_HZ

    def __init__(self, name, seed=0, seconds=None, axes=None, params=None,
                 sensor_config=None, logger_id=None, powered=None):
        self.plan = name if isinstance(name, Plan) else get_plan(name)
        self.seed = seed
        self.seconds = float(self.plan.seconds if seconds is None else seconds)
        P = params or Params()
        # pedalling or gliding: the scenario's own condition unless asked for (powered)
        powered = self.plan.powered if powered is None else bool(powered)
        if powered != P.pilot.powered:
            P = P.with_(pilot=dict(powered=powered))
        if self.plan.thermals and not P.atmosphere.thermals:
            P = P.with_(atmosphere=dict(thermals=True))
        self.P = P
        self.model = Model(P)
        self.cfg = sensor_config or sensors.SensorConfig()
        # the mount: as asked, else the one the plan is flown with
        self.cfg.axes = sensors.resolve_axes(self.plan.axes if axes is None else axes)
        self.dt = 1.0 / TICK_HZ
        self.Ad, self.Bd = self.model.discrete(self.dt)
        # the pilot's feedback loops (pilot.loops: held, regulator, easing, tracking)
        self._ci = [self.model.input_index(c) for c in CONTROLS]
        self._K = pilot.loops(self.model, self.plan)
        closed = [self.Ad + self.Bd[:, self._ci] @ K for K in self._K[1:]]
        self._step = Stepper([self.Ad] + closed, self.Bd, BLOCK)
        self.event_marks = [int(round(t * TICK_HZ)) for t in self.plan.starts()
                            if t < self.seconds]
        self._x = np.zeros(self.model.n_states)
        self._rng_gust = np.random.default_rng([seed, 1])
        self._rng_local = np.random.default_rng([seed, 3])
        self.logger_id = logger_id   # whose sensors (sensors.parts); None: nominal ones
        self._conv = sensors.Converter(self.cfg, self.dt, np.random.default_rng([seed, 2]),
                                       logger_id)
        self._made = 0               # ticks generated
        self._sent = 0               # ticks handed out
        self._pending = []
        self._truth = {"t": [], "U": [], "X": [], "eng": [], "counts": []}

    @property
    def axes(self):
        """{channel: body axis} of the gyros and accelerometers (the mount)."""
        return dict(self.cfg.axes)

    # -- the signal-source interface ---------------------------------------------------
    def next_ticks(self, n):
        """The next n ticks of ADC counts, shape (n, 16), dtype '<i2'."""
        while sum(len(p) for p in self._pending) < n:
            self._pending.append(self._segment())
        buf = np.concatenate(self._pending) if len(self._pending) > 1 else self._pending[0]
        out, rest = buf[:n], buf[n:]
        self._pending = [rest] if len(rest) else []
        self._sent += n
        return np.ascontiguousarray(out, dtype="<i2")

    def write_truth(self, path):
        """Write the truth of the ticks handed out so far to an HDF5 file."""
        truth.write(path, self, self.truth())

    # -- generation ---------------------------------------------------------------------
    def _inputs(self, t):
        m = self.model
        U = np.zeros((len(t), len(m.sys.inputs)))
        ctl = self.plan.inputs(t) * DEG
        ctl[t >= self.seconds] = 0.0
        for i, c in enumerate(CONTROLS):
            U[:, m.input_index(c)] = ctl[:, i]
        noise = atmosphere.noise(self._rng_gust, len(t), self.dt)
        for i, name in enumerate(atmosphere.NOISES):
            U[:, m.input_index(name)] = noise[:, i]
        if atmosphere.LOCAL[0] in m.sys.inputs:      # a stream of their own
            noise = atmosphere.noise(self._rng_local, len(t), self.dt, atmosphere.LOCAL)
            for i, name in enumerate(atmosphere.LOCAL):
                U[:, m.input_index(name)] = noise[:, i]
        U[:, m.input_index("w_th")] = atmosphere.thermal_updraft(self.P, t, self.seed)
        ped = pilot.pedal_inputs(self.P, t, self.seed)
        for i, name in enumerate(pilot.INPUTS):
            U[:, m.input_index(name)] = ped[:, i]
        return U

    def _segment(self):
        t = (self._made + np.arange(SEGMENT)) * self.dt
        U = self._inputs(t)
        # the pilot takes or leaves the controls on a 0.1 s grid (BLOCK ticks)
        who_b = pilot.schedule(self.P, self.plan, t[::BLOCK], self.seconds)
        who = np.repeat(who_b, BLOCK)
        X, self._x = self._step.run(self._x, U, who_b)
        for w in np.unique(who[who > 0]):                    # what the pots see
            sel = who == w
            U[np.ix_(sel, self._ci)] += X[sel] @ self._K[w].T
        sig = self.model.signals(X, U)
        eng = sensors.engineering(sig, self.P, self.cfg)
        crank = pilot.crank_phase(self.P, t, self.seed) if self.P.pilot.powered else None
        counts = self._conv.counts(self._conv.volts(eng, crank), t)
        self._made += SEGMENT
        if t[0] < MAX_TRUTH_SECONDS:
            for k, v in (("t", t), ("U", U), ("X", X), ("eng", eng), ("counts", counts)):
                self._truth[k].append(v.astype(np.float32) if k in ("U", "X", "eng") else v)
        return counts

    def truth(self):
        """Truth arrays for the ticks handed out so far (dict of numpy arrays)."""
        n = self._sent
        out = {}
        for k, parts in self._truth.items():
            a = np.concatenate(parts) if parts else np.zeros((0,))
            out[k] = a[:n]
        sig = self.model.signals(out["X"].astype(float), out["U"].astype(float)) \
            if len(out["X"]) else {}
        out["signals"] = sig
        return out


def scenario_source(name, seed=0, seconds=None, axes=None, **kw):
    """A FlightSource for the named scenario (see ``scenario_names()``); "calibration" is
    the ground calibration run on the rig (rig.CalibrationSource). logger_id=N: that
    logger's own sensors (sensors.parts), default the nominal ones."""
    if name == CALIBRATION:
        return calibration_source(seed=seed, seconds=seconds, axes=axes, **kw)
    return FlightSource(name, seed=seed, seconds=seconds, axes=axes, **kw)

