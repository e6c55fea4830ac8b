"""The structural modes of a flight from its strain gauges and gyros alone (output-only:
the loads that shake the structure, turbulence and the pilot, are not measured).

    1. the window (default the whole flight), its longest stretch without gaps
    2. every channel high-passed (the rigid-body motion is not a structural mode)
    3. pedalling found on every channel, accelerometers too (harmonics.find), and taken
       out of the channels the modes come from (harmonics.remove)
    4. SSI-COV, stabilisation diagram, clusters, bootstrap (oma.identify) on the strain
       gauges and gyros, each scaled to unit variance
       (a second pass with short lags, short_lag_pass, joins its modes)
    5. each mode: a line at a pedalling multiple, or a pole inside the band its removal
       notched, is a harmonic; the channels that see it;
       the nearest Table 4 mode; Table 4's close pairs separated or said unresolved

Damping bounds: the bootstrap's spread, never below Au's asymptotic bound for a record
of this length (Au, MSSP 48, 2014: CoV(zeta) ~ 1 / sqrt(2 pi zeta N_c), N_c cycles).
"""
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from . import FrequencyError, evidence, harmonics, mlpass, oma
from .groups import channel_groups
from .settings import MODAL
from .spectra import STRAINS, TABLE4_MODES

CLOSE_PAIRS = ((10, 11), (12, 13))   # Table 4's pairs 4 % and 3 % apart
# which channel group (groups.py) each Table 4 mode shows in, by its description
FAMILY = {7: "wing symmetric", 8: "tail boom sideways", 9: "wing antisymmetric",
          10: "wing symmetric", 11: "tail boom sideways", 12: "tail boom up-down",
          13: "wing symmetric", 14: "wing antisymmetric", 15: "wing antisymmetric",
          16: "wing symmetric"}
SHAPE_SHARE = 0.3                    # a channel sees a mode: |shape| >= 30 % of the largest
SHORT_LAGS = ", short lags"           # the short-lag pass's points in the diagram: group + this
FIT_NOTE = ("spectral fit (no resamples: bounds from its curvature and its distance "
            "from SSI's cluster)")
MIN_TOEPLITZ = 80                    # rows of a group's Toeplitz matrix, at least
MERGE_FREQ = 0.015                   # two groups' modes this close are one (Table 4's
#                                      closest pair is 3 % apart)
SHARP_DAMPING = 0.05                 # a mode damped less is a sharp peak, whose frequency
WANDER_LIMIT = 6.0                   # spread stays within this many of Au's law (its
#   CoV ~ sqrt(zeta / (2 pi N_c))). Measured over 48 seeds: the true modes damped under
#   3.5 % (Table 4's 10) spread 0.8-4.3 times it, the noise poles there 7-16 times
#   (lightly damped poles in a gauge with no such mode: tail_up at 3.2-4.9 Hz)
COLOUR_BIAS = 0.5                    # a frequency bound of at least this times zeta^2 of
#   the frequency: output-only methods take the loads as white, and a load spectrum
#   falling as f^s moves a mode's apparent resonance by ~ s zeta^2 / 2 of its frequency
#   (the peak of f^s |H|^2), nothing for a 4 %-damped mode, 3 % for a 25 %-damped one.
#   Measured over 36 seeds: the simulator's modes damped > 15 % lay within 1/2/3 of
#   their bounds for 56/87/97 % of the reported modes without this term, 69/97/100 %
#   with it; those damped less, 60/90/97 % either way


@dataclass
class ModalResult:
    kind: str                     # "mode" | "harmonic"
    freq_hz: float
    damping: float
    freq_bound: float             # 1 sigma; NaN when not determined
    damping_bound: float
    channels: list
    table4: int = None            # nearest Table 4 mode number, None: none within 15 %
    table4_freq_hz: float = None
    support: float = None         # share of bootstrap resamples that found it
    orders: tuple = ()
    note: str = ""
    group: str = ""               # the channel group(s) that found it (groups.py)


@dataclass
class FlightModes:
    window: tuple                 # (start, end) s actually analysed
    channels: list                # the channels the modes come from
    modes: list = field(default_factory=list)        # ModalResult, by frequency
    pairs: list = field(default_factory=list)        # close-pair verdicts (dicts)
    points: list = field(default_factory=list)       # (group, stabilisation.DiagramPole)
    harmonics: list = field(default_factory=list)    # harmonics.Harmonic
    spectrum: tuple = None        # (freq, summed normalised PSD) for the diagram
    notes: list = field(default_factory=list)


def modal_channels(fl):
    """Strain gauges and gyros of the flight (the modes come from these)."""
    return [c for c in STRAINS if c in fl.channels] + \
        [c for c in fl.channels if c.startswith("gyro")]


def _pedal_channels(fl):
    return modal_channels(fl) + [c for c in fl.channels if c.startswith("accel")]


def _stretch(fl, names, window):
    """Sample slice of the longest gap-free stretch of these channels in the window."""
    t = fl.time
    ok = np.all([np.isfinite(fl.channels[c]) for c in names], axis=0)
    if window is not None:
        ok &= (t >= window[0]) & (t <= window[1])
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    runs = list(zip(edges[::2], edges[1::2]))
    if not runs:
        return None
    a, b = max(runs, key=lambda r: r[1] - r[0])
    return slice(int(a), int(b))


def _highpassed(fl, names, sl, s):
    from scipy.signal import butter, sosfiltfilt

    Y = np.column_stack([fl.channels[c][sl] for c in names])
    Y = Y - Y.mean(axis=0)
    sos = butter(4, s.highpass_hz, "highpass", fs=fl.rate_hz, output="sos")
    return sosfiltfilt(sos, Y, axis=0)


def au_damping_bound(freq_hz, damping, seconds):
    """Au's asymptotic 1-sigma damping bound for a record of that length."""
    cycles = max(freq_hz * seconds, 1.0)
    return damping / np.sqrt(2.0 * np.pi * max(damping, 1e-4) * cycles)


def au_frequency_share(freq_hz, damping, seconds):
    """Au's asymptotic 1-sigma frequency bound, as a share of the frequency."""
    cycles = max(freq_hz * seconds, 1.0)
    return np.sqrt(max(damping, 1e-4) / (2.0 * np.pi * cycles))


def _wanders(m, seconds):
    """A lightly damped pole whose frequency wanders over the resamples and orders far
    more than Au's uncertainty law lets a mode that sharp: a noise pole."""
    return m.damping < SHARP_DAMPING and \
        m.freq_bound > WANDER_LIMIT * au_frequency_share(m.freq_hz, m.damping, seconds) * m.freq_hz


def _harmonic_of(freq, damping, lines, s):
    """The pedalling line a pole is: near a multiple and lightly damped (the line, or
    what its removal left), or, whatever its damping, within harmonic_band_hz of it
    (what is left there is the removal's, and a longer record makes it stable)."""
    for h in lines:
        if abs(freq - h.freq_hz) <= s.harmonic_band_hz or (
                abs(freq - h.freq_hz) <= s.harmonic_tolerance * h.freq_hz and
                damping < s.harmonic_damping):
            return h
    return None


def _nearest_table4(freq, s, group=""):
    """The nearest Table 4 mode within the tolerance, one of the group's family first
    (a mode the wing gauges' sum finds at 2.3 Hz is the wing's 13, not the boom's 12)."""
    near = [m for m in TABLE4_MODES if abs(m[1] - freq) <= s.table4_tolerance * m[1]]
    own = [m for m in near if FAMILY.get(m[0]) and FAMILY[m[0]] in group]
    pick = own or near
    if not pick:
        return None, None
    number, f0, _ = min(pick, key=lambda m: abs(m[1] - freq))
    return number, f0


def _pairs(modes):
    """Table 4's close pairs: separated when two reported modes sit nearer each member
    than the other, unresolved when one reported mode lies between or beside them."""
    table = {n: f for n, f, _ in TABLE4_MODES}
    out = []
    for a, b in CLOSE_PAIRS:
        lo, hi = table[a], table[b]
        near = [m for m in modes if m.kind == "mode" and
                lo * 0.95 <= m.freq_hz <= hi * 1.05]
        entry = {"table4": [a, b], "frequency_hz": [lo, hi]}
        if len(near) >= 2:
            near = sorted(near, key=lambda m: m.freq_hz)
            entry.update(resolved=True, found_hz=[m.freq_hz for m in near],
                         note=f"separated: {len(near)} modes between {lo * 0.95:.2f} and "
                              f"{hi * 1.05:.2f} Hz")
            if near[0].table4 == near[-1].table4:     # the families did not tell them apart
                near[0].table4, near[0].table4_freq_hz = a, lo
                near[-1].table4, near[-1].table4_freq_hz = b, hi
        elif len(near) == 1:
            m = near[0]
            entry.update(resolved=False, found_hz=[m.freq_hz],
                         note=f"one mode at {m.freq_hz:.3f} Hz for Table 4's {lo} and {hi} "
                              "Hz: not separated by these data (a longer record, or a "
                              "flight that excites one of them more)")
            m.note = (m.note + "; " if m.note else "") + \
                f"unresolved: Table 4 modes {a} and {b} ({lo}/{hi} Hz)"
        else:
            entry.update(resolved=False, found_hz=[], note="neither found")
        out.append(entry)
    return out


def _group_settings(s, n_columns, rows=None):
    """Block rows and orders for a group of n columns: the Toeplitz matrix at least
    MIN_TOEPLITZ wide, so one or two channels still reach the orders many do (or `rows`
    block rows, the short-lag pass's); orders the rows can hold."""
    i = rows or max(s.block_rows, -(-MIN_TOEPLITZ // n_columns))
    top = min(max(s.orders), (i - 2) * n_columns)     # the full U has no shift solution
    return replace(s, block_rows=i, orders=tuple(o for o in s.orders if o <= top))


class Records(NamedTuple):
    lines: list           # harmonics.Line: the pedalling found
    channels: dict        # modal channel -> its record, high-passed, pedalling out
    groups: list          # [(groups.Group, its columns)]


def group_records(fl, pedal, sl, s=MODAL):
    """The Records of stretch sl: the modal channels high-passed, the pedalling found
    (on `pedal`, _pedal_channels) and taken out, combined by channel group.
    flight_modes and the bench scripts that study its clusters start here."""
    names = modal_channels(fl)
    YA = _highpassed(fl, pedal, sl, s)
    lines = harmonics.find(YA, pedal, fl.rate_hz, s)
    Y = harmonics.remove(YA[:, :len(names)], fl.rate_hz, lines)
    columns = {n: Y[:, k] for k, n in enumerate(names)}
    return Records(lines, columns,
                   [(g, g.columns(columns)) for g in channel_groups(names, fl.axes)])


def _unit_variance(Y):
    """Each column over its standard deviation (a dead one left as it is)."""
    sd = Y.std(axis=0)
    return Y / np.where(sd > 0, sd, 1.0)


def identify_group(Y, rate, s=MODAL, rows=None):
    """oma.identify on one group's columns as flight_modes runs it (prewhitened as the
    settings say, and once more when the group's spectrum is steep, each column scaled
    to unit variance, the group's block rows, or `rows` of them)."""
    gs = _group_settings(s, Y.shape[1], rows)
    for _ in range(s.prewhiten + (spectral_slope(Y, rate, s) < s.whiten_slope)):
        Y = np.diff(Y, axis=0)
    return oma.identify(_unit_variance(Y), rate, int(s.segment_s * rate), gs)


def spectral_slope(Y, rate, s=MODAL):
    """The log-log slope of the columns' summed spectrum (each at unit variance, as the
    diagram's) over the modal band: -2 is a spectrum falling as f^-2."""
    f, P = _summed_spectrum(_unit_variance(Y), rate)
    band = (f >= s.band_hz[0]) & (f <= s.band_hz[1])
    return float(np.polyfit(np.log(f[band]), np.log(P[band] + 1e-300), 1)[0])


def short_lag_pass(Y, rate, s=MODAL):
    """identify_group with s.short_lag_rows block rows over s.band_hz up to
    s.short_lag_max_hz, or None when the settings ask none. Short lags (28 rows, 1.4 s)
    are where a 20 %-damped mode's correlations still stand above their noise; the
    first pass's longer ones form the lightly damped modes (docs/FREQUENCY.md)."""
    if s.short_lag_rows < 1:
        return None
    top = min(s.short_lag_max_hz, s.band_hz[1])
    return identify_group(Y, rate, replace(s, band_hz=(s.band_hz[0], top)), s.short_lag_rows)


def spectral_pass(Y, rate, ssi_results, lines, s=MODAL):
    """mlpass.identify on one group's columns (scaled as identify_group scales them),
    started from the SSI passes' clusters; None when the settings ask none."""
    if s.ml_pass < 1:
        return None
    return mlpass.identify(_unit_variance(Y), rate, ssi_results, lines, s)


def _modes_of_group(group, Y, rate, lines, seconds, s):
    res = identify_group(Y, rate, s)
    short = short_lag_pass(Y, rate, s)
    kept = res.modes if short is None else evidence.distinct(
        res.modes + [m for m in short.modes if m.support >= s.short_lag_min_support])
    ml = spectral_pass(Y, rate, (res, short), lines, s)
    fitted = set()
    if ml is not None:
        # where SSI has a mode, its estimate stays (letting the tighter-bounded of the
        # two stand: one false mode more over seeds 0-15, one match more)
        extra = [m for m in mlpass.reported(ml, s)
                 if not any(len(evidence.distinct([m, k])) < 2 for k in kept)]
        fitted = {id(m) for m in extra}
        kept = evidence.distinct(kept + extra)
    found = []
    for m in kept:
        by_fit = id(m) in fitted
        line = _harmonic_of(m.freq_hz, m.damping, lines, s)
        kind = "harmonic" if line is not None else "mode"
        if kind == "mode" and _wanders(m, seconds):
            continue
        zb = max(m.damping_bound, au_damping_bound(m.freq_hz, m.damping, seconds))
        fb = float(np.hypot(m.freq_bound, COLOUR_BIAS * m.damping ** 2 * m.freq_hz))
        t4, f4 = _nearest_table4(m.freq_hz, s, group.name) if kind == "mode" else (None, None)
        note = f"pedalling harmonic {line.number}" if line is not None else ""
        if by_fit:
            note = (note + "; " if note else "") + FIT_NOTE
        found.append(ModalResult(kind, m.freq_hz, m.damping, fb, zb,
                                 group.seen_by(m.shape, SHAPE_SHARE), t4, f4,
                                 None if by_fit else m.support, m.orders, note,
                                 group=group.name))
    points = [(group.name, p) for p in res.points]
    if short is not None:
        points += [(f"{group.name}{SHORT_LAGS}", p) for p in short.points]
    return found, points


def _merge(found):
    """One entry per mode: a mode two groups both find (within MERGE_FREQ and their
    damping bounds) is one, with both groups' channels; the better-bounded is kept."""
    out = []
    for m in sorted(found, key=lambda r: r.freq_hz):
        twin = next((o for o in out if o.kind == m.kind and
                     abs(o.freq_hz - m.freq_hz) <= MERGE_FREQ * o.freq_hz and
                     abs(o.damping - m.damping) <= 2 * np.hypot(o.damping_bound,
                                                                m.damping_bound)), None)
        if twin is None:
            out.append(m)
            continue
        keep, other = (twin, m) if twin.freq_bound <= m.freq_bound else (m, twin)
        keep.channels = list(dict.fromkeys(keep.channels + other.channels))
        keep.group = f"{keep.group}, {other.group}"
        if keep is m:
            out[out.index(twin)] = m
    return out


def _harmonics(lines, poles):
    """One entry per pedalling harmonic: the line's frequency (from the spectra) and,
    when a group's diagram held it as a pole, that pole's damping and bounds (the
    lightest-damped one); else the damping from the line's width."""
    out = []
    for h in lines:
        mine = [p for p in poles if p.note == f"pedalling harmonic {h.number}"]
        channels = list(dict.fromkeys(list(h.channels) + [c for p in mine for c in p.channels]))
        if mine:
            p = min(mine, key=lambda q: q.damping)
            out.append(ModalResult("harmonic", h.freq_hz, p.damping, p.freq_bound,
                                   p.damping_bound, channels, support=p.support,
                                   orders=p.orders, note=f"pedalling harmonic {h.number}",
                                   group=p.group))
        else:
            out.append(ModalResult("harmonic", h.freq_hz, h.damping, np.nan, np.nan, channels,
                                   note=f"pedalling harmonic {h.number} (a line in the "
                                        "spectra; damping from its width)"))
    return out


def flight_modes(fl, window=None, s=MODAL):
    """The FlightModes of a FlightData over window (start, end) s, or the whole flight."""
    names = modal_channels(fl)
    pedal = _pedal_channels(fl)
    sl = _stretch(fl, pedal, window)
    rate = fl.rate_hz
    if sl is None or (sl.stop - sl.start) < 2 * s.segment_s * rate:
        raise FrequencyError("too short a stretch without gaps for a modal analysis "
                             f"(needs {2 * s.segment_s:.0f} s or more)")
    out = FlightModes((float(fl.time[sl.start]), float(fl.time[sl.stop - 1])), names)
    if window is not None and (out.window[0] > window[0] + 1 or out.window[1] < window[1] - 1):
        out.notes.append(f"gaps: analysed {out.window[0]:.1f}-{out.window[1]:.1f} s, the "
                         "longest stretch without any")
    lines, _, grouped = group_records(fl, pedal, sl, s)
    out.harmonics = lines
    seconds = (sl.stop - sl.start) / rate
    found, points, stack = [], [], []
    for group, Z in grouped:
        stack.append(_unit_variance(Z))
        got, pts = _modes_of_group(group, Z, rate, lines, seconds, s)
        found += got
        points += pts
    out.points = points
    out.spectrum = _summed_spectrum(np.hstack(stack), rate)
    out.modes = [m for m in _merge(found) if m.kind == "mode"] + \
        _harmonics(lines, [m for m in found if m.kind == "harmonic"])
    out.modes.sort(key=lambda r: r.freq_hz)
    out.pairs = _pairs(out.modes)
    return out


def _summed_spectrum(Y, rate):
    """(freq, the columns' spectra summed): Welch, 25.6-s segments."""
    from scipy.signal import welch

    f, P = welch(Y, fs=rate, nperseg=min(len(Y), int(25.6 * rate)), axis=0)
    return f, P.sum(axis=1)
