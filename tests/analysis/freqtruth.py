"""The simulator's noise-free frequency responses and modes, for checking the frequency
room (tests and bench only: the host never sees them).

`response(src, control, channel, freq)`: H of the recorded channel per unit of the
recorded control, in the flight file's units (the flight model's accelerations are in g,
flightgen writes m s-2), from the model's linear system (ledlmodel.response). Both
channels pass the same recording filter, so their ratio is H itself.
"""
import h5py
import numpy as np

import flightgen as fg
from ledl.vocab import G0
from ledlmodel import sensors
from ledlmodel.response import frequency_response


def response(src, control, channel, freq):
    fr = frequency_response(np.asarray(freq, float), inputs=(control,), outputs=(channel,),
                            params=src.P, axes=src.axes)
    H = fr.of(channel, control)
    return H * G0 if sensors.CHANNELS[channel][0] == "g" else H


def cruise(folder, seed, seconds=None):
    """(flight file, the truth's structural modes) of a simulated powered cruise (the
    card's scenario for the modes; seconds: its length, default five minutes), written
    into folder."""
    frames, src = fg.simulate("powered-cruise", seed=seed, seconds=seconds)
    path = fg.write_flight(folder / f"cruise-{seed}.h5", frames, axes=src.axes)
    truth = folder / f"cruise-{seed}-truth.h5"
    src.write_truth(truth)
    return path, structural_modes(truth)


def structural_modes(truth_path):
    """[(Table 4 number, frequency Hz, damping ratio)] of the truth file's /modes."""
    with h5py.File(truth_path, "r") as h:
        rows = h["modes/structural"][...]
    return [(int(r["number"]), float(r["freq_hz"]), float(r["zeta"])) for r in rows]


def modes_at_lines(reported, f0):
    """The reported modes lightly damped (<= 6 %) within 3 % of the pedalling's first
    two multiples of f0: what should have been a harmonic (issue 23)."""
    return [m for m in reported if m["kind"] == "mode" and m["damping"] <= 0.06 and
            any(abs(m["frequency_hz"] - k * f0) <= 0.03 * k * f0 for k in (1, 2))]


def score_modes(reported, truth, tolerance=0.03, damping_tolerance=0.4):
    """(matched Table 4 numbers, reported modes that are not true ones) for a list of
    reported dicts (the JSON's modes): matched = within 3 % in frequency and 40 % in
    damping, or within 3 of an informative damping bound (at most half the damping);
    not a true one = no simulator mode within max(3 %, 3 frequency bounds)."""
    matched, false = set(), []
    for m in (r for r in reported if r["kind"] == "mode"):
        f, z, zb = m["frequency_hz"], m["damping"], m["damping_bound"] or np.inf
        n, f0, z0 = min(truth, key=lambda t: abs(t[1] - f))
        close = abs(f / f0 - 1) <= tolerance
        damped = abs(z / z0 - 1) <= damping_tolerance or (abs(z - z0) <= 3 * zb and
                                                          zb <= 0.5 * z)
        if close and damped:
            matched.add(n)
        if abs(f - f0) > max(tolerance * f0, 3 * (m["frequency_bound"] or 0.0)):
            false.append(m)
    return matched, false
