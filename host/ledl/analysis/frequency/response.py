"""A frequency response as plain data (as python-control's FrequencyResponseData): the
frequencies, the complex response, its coherence and random error, the input and output
names and units. Fits, plots, the JSON and the report take these."""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FrequencyResponse:
    input: str                    # the control, e.g. "rudder"
    output: str                   # what it moves, e.g. "yaw rate"
    channel: str                  # the output's channel in the flight file, e.g. "gyro1"
    input_units: str              # UDUNITS, as in the HDF5 ("degree")
    output_units: str             # ("degree/s")
    freq_hz: np.ndarray
    H: np.ndarray                 # complex, output units per input unit; NaN: not served
    coherence: np.ndarray         # gamma^2, 0..1
    random_error: np.ndarray      # normalised random error of |H|, 1 sigma (inf: none)
    reliable_coherence: float = 0.8   # drawn as reliable from this coherence up
    usable_coherence: float = 0.6     # used in fits from this coherence up (CIFER)

    @property
    def units(self):
        return f"{self.output_units} per {self.input_units}"

    @property
    def magnitude_db(self):
        with np.errstate(divide="ignore", invalid="ignore"):
            return 20.0 * np.log10(np.abs(self.H))

    @property
    def phase_deg(self):
        """Unwrapped over the served frequencies, starting within (-180, 180]."""
        ph = np.full(len(self.H), np.nan)
        ok = np.isfinite(self.H)
        if ok.any():
            ph[ok] = np.degrees(np.unwrap(np.angle(self.H[ok])))
        return ph

    @property
    def reliable(self):
        return np.isfinite(self.H) & (self.coherence >= self.reliable_coherence)

    @property
    def usable(self):
        return np.isfinite(self.H) & (self.coherence >= self.usable_coherence)

    def reliable_band(self, lo=None, hi=None):
        """(first, last) frequency of the longest run of reliable frequencies, or None."""
        ok = self.reliable.copy()
        if lo is not None:
            ok &= self.freq_hz >= lo
        if hi is not None:
            ok &= self.freq_hz <= hi
        edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
        runs = list(zip(edges[::2], edges[1::2]))
        if not runs:
            return None
        a, b = max(runs, key=lambda r: r[1] - r[0])
        return float(self.freq_hz[a]), float(self.freq_hz[b - 1])

    def to_dict(self):
        """The issue's JSON: lists with null where no window served a frequency."""
        def clean(a, digits):
            return [None if not np.isfinite(v) else round(float(v), digits) for v in a]
        return {"input": self.input, "output": self.output, "channel": self.channel,
                "units": self.units,
                "frequency_hz": clean(self.freq_hz, 5),
                "magnitude_db": clean(self.magnitude_db, 3),
                "phase_deg": clean(self.phase_deg, 2),
                "coherence": clean(self.coherence, 4),
                "random_error": clean(np.where(np.isfinite(self.random_error),
                                               self.random_error, np.nan), 4),
                "reliable_coherence": self.reliable_coherence}
