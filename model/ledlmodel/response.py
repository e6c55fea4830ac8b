"""The simulator's noise-free response: state-space matrices from every model input to every
channel, and frequency responses H(f), in the channels' engineering units.

The channel values (``sensors.engineering``) are linear in the model's signals, which are
linear in its states and inputs, so about trim

    x' = A x + B u,        channel = y0 + C x + D u

exactly what the simulator flies (before sensor noise, pedalling pickup, the analog
filter and the ADC). Controls are inputs in degrees under their channel names
("elevator", "rudder", "aileron": the pots read them, so H(rudder -> rudder) = 1); the
other inputs keep the model's names and units (gust noises n_u n_v n_w n_p, w_th in m/s,
ped_heave N, ped_roll and ped_pitch N m, ped_thrust N). Outputs are the 16 channels in
the flight model's units (``sensors.CHANNELS``: deg, deg/s, g of 9.81 m/s^2, N m, m/s).

``frequency_response`` is, by default, the exact discrete-time response of the simulation
at its 200 Hz tick (zero-order hold, as the simulator steps it). Every channel then passes
the same analog filter and the logger's 5 Hz filter (``recording_filter``), so the ratio of
two recorded channels (a response over the control pot that drove it) is H itself; the
response of a recorded channel to the true deflection is H times the recording filter.
The truth file keeps A, B, C, D (``/linear``), and ``from_truth(path)`` reads them back,
so a test can compute H from a flight's truth alone.
"""

from dataclasses import dataclass
import json
import math

import numpy as np

from . import sensors
from .linsys import discretize
from .model import CONTROLS, Model
from .params import DEG, Params

# the model's control inputs under the pots' channel names (deg)
CONTROL_CHANNELS = {"de": "elevator", "dr": "rudder", "da": "aileron"}
INPUT_UNITS = {"elevator": "deg", "rudder": "deg", "aileron": "deg",
               "n_u": "1", "n_v": "1", "n_w": "1", "n_p": "1", "w_th": "m/s",
               "ped_heave": "N", "ped_roll": "N m", "ped_pitch": "N m", "ped_thrust": "N"}
FIRMWARE_ALPHA = 37 / 256        # the logger's filter, y += (x - y) * 37/256 at 200 Hz
OVERSAMPLE_HZ = sensors.TICK_HZ


@dataclass(frozen=True)
class LinearModel:
    """x' = A x + B u, channel = y0 + C x + D u (continuous time, SI states)."""
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    y0: np.ndarray                # channel values at trim
    states: tuple
    inputs: tuple
    outputs: tuple
    units: dict                   # output -> units
    input_units: dict             # input -> units

    def discrete(self, dt=1.0 / OVERSAMPLE_HZ):
        """(Ad, Bd): the zero-order-hold discretisation the simulator steps."""
        return discretize(self.A, self.B, dt)


@dataclass(frozen=True)
class FrequencyResponse:
    freq_hz: np.ndarray
    inputs: tuple
    outputs: tuple
    H: np.ndarray                 # complex, (n_freq, n_outputs, n_inputs)
    units: dict                   # output -> "<output units> per <input units>"

    def of(self, output, input):
        """H of one output to one input, complex, over freq_hz."""
        return self.H[:, self.outputs.index(output), self.inputs.index(input)]

    def magnitude_db(self, output, input):
        return 20 * np.log10(np.abs(self.of(output, input)))

    def phase_deg(self, output, input):
        return np.degrees(np.unwrap(np.angle(self.of(output, input))))


def linear_model(params=None, axes=None, sensor_config=None):
    """The flight model's linear system from inputs to channels (see the module doc).

    params: Params (default the nominal aircraft); axes: the gyro and accelerometer mount
    ("lateral", "longitudinal" or a dict), as the source would fly it."""
    P = params or Params()
    cfg = sensor_config or sensors.SensorConfig()
    cfg.axes = sensors.resolve_axes(axes if axes is not None else cfg.axes)
    model = Model(P)
    names = list(model.sigs)
    # the channels' response to each signal, one at a time (they are linear in them)
    probe = np.vstack([np.zeros(len(names)), np.eye(len(names))])
    eng = sensors.engineering({n: probe[:, i] for i, n in enumerate(names)}, P, cfg)
    y0, E = eng[0], (eng[1:] - eng[0]).T                 # (16,), (16, n_signals)
    C, D = E @ model._Cx, E @ model._Cu
    B = model.B.copy()
    inputs = list(model.sys.inputs)
    for c in CONTROLS:                                   # controls per degree
        i = inputs.index(c)
        B[:, i] *= DEG
        D[:, i] *= DEG
        inputs[i] = CONTROL_CHANNELS[c]
    units = {n: sensors.CHANNELS[n][0] for n in sensors.NAMES}
    return LinearModel(model.A, B, C, D, y0, tuple(model.sys.states), tuple(inputs),
                       sensors.NAMES, units, {n: INPUT_UNITS.get(n, "1") for n in inputs})


def frequency_response(freq_hz, inputs=("elevator", "rudder", "aileron"), outputs=None,
                       params=None, axes=None, model=None, discrete=True):
    """H(f) from each input to each output (channel names), complex, in the outputs' units
    per the inputs' (deg/s per deg of rudder, g per deg of elevator, ...).

    discrete: the exact response of the 200 Hz zero-order-hold simulation (default);
    False: the continuous-time model. model: a LinearModel (e.g. from_truth(path)) instead
    of building one from params and axes."""
    lm = model or linear_model(params, axes)
    f = np.atleast_1d(np.asarray(freq_hz, float))
    outputs = tuple(outputs or lm.outputs)
    ii = [lm.inputs.index(n) for n in inputs]
    oi = [lm.outputs.index(n) for n in outputs]
    C, D = lm.C[oi], lm.D[np.ix_(oi, ii)]
    if discrete:
        dt = 1.0 / OVERSAMPLE_HZ
        A, B = lm.discrete(dt)
        s = np.exp(2j * math.pi * f * dt)                # z on the unit circle
    else:
        A, B = lm.A, lm.B
        s = 2j * math.pi * f
    B = B[:, ii]
    n = len(A)
    H = np.empty((len(f), len(oi), len(ii)), complex)
    for k, sk in enumerate(s):
        H[k] = C @ np.linalg.solve(sk * np.eye(n) - A, B) + D
    units = {o: f"{lm.units[o]} per {lm.input_units[lm.inputs[ii[0]]]}" for o in outputs} \
        if len(ii) == 1 else {o: lm.units[o] for o in outputs}
    return FrequencyResponse(f, tuple(inputs), outputs, H, units)


def recording_filter(freq_hz, analog_cutoff_hz=sensors.ANALOG_CUTOFF_HZ):
    """The response every channel passes on its way to the flight file: the analog
    anti-alias pole, sampled per 200 Hz tick, then the logger's single-pole filter
    (docs/FORMAT.md "Sampling"); decimation to 20 Hz aliases what is above 10 Hz."""
    f = np.atleast_1d(np.asarray(freq_hz, float))
    dt = 1.0 / OVERSAMPLE_HZ
    z = np.exp(2j * math.pi * f * dt)
    a = math.exp(-2 * math.pi * analog_cutoff_hz * dt)
    # Converter.counts samples the filter at the end of each tick: y = a X + (1 - a) u
    analog = (1 - a) / (1 - a / z) * (1 + 0j)
    k = FIRMWARE_ALPHA
    firmware = k / (1 - (1 - k) / z)
    return analog * firmware


def write(group, lm):
    """Store a LinearModel in an HDF5 group (the truth file's /linear)."""
    for name in ("A", "B", "C", "D", "y0"):
        group.create_dataset(name, data=getattr(lm, name))
    group.attrs.update({"states": json.dumps(list(lm.states)),
                        "inputs": json.dumps(list(lm.inputs)),
                        "outputs": json.dumps(list(lm.outputs)),
                        "units": json.dumps(lm.units),
                        "input_units": json.dumps(lm.input_units),
                        "equations": "x' = A x + B u, channel = y0 + C x + D u; controls "
                                     "in deg, channels in their units",
                        "tick_hz": OVERSAMPLE_HZ})


def from_truth(path):
    """The LinearModel a truth file's /linear group holds."""
    import h5py

    with h5py.File(path, "r") as f:
        g = f["linear"]
        arrays = {k: g[k][...] for k in ("A", "B", "C", "D", "y0")}
        a = {k: json.loads(g.attrs[k]) for k in ("states", "inputs", "outputs", "units",
                                                  "input_units")}
    return LinearModel(states=tuple(a["states"]), inputs=tuple(a["inputs"]),
                       outputs=tuple(a["outputs"]), units=a["units"],
                       input_units=a["input_units"], **arrays)
