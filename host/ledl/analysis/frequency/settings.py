"""The tuning numbers of the frequency room, apart from the algorithms that use them (as
pyOMA2 keeps its run parameters in run_params.py): each a frozen dataclass with defaults
and where each default comes from. An algorithm takes one of these; a caller that wants
other settings builds one with `dataclasses.replace`.
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class ResponseSettings:
    """Composite frequency responses from several window lengths (CIFER, Tischler &
    Remple ch. 7)."""
    # window lengths, s: CIFER uses 5; the longest, 20 s, holds three periods of 0.15 Hz and
    # still gives ~4 independent averages in a 40-s sweep's record
    windows_s: tuple = (20.0, 14.0, 10.0, 7.0, 5.0)
    overlap: float = 0.8            # CIFER's 80 % overlap
    taper: float = 0.5              # Tukey taper fraction: a Hann window (1.0) weights a
    #                                 linear sweep's first seconds and their delayed response
    #                                 differently (+2-5 dB at 0.15 Hz measured); 0.2 leaks
    #                                 more at the edges of the band; 0.5 measured best
    periods_per_window: float = 3.0  # a window serves frequencies with >= 3 periods in it
    #                                 (2 left a +1-2 dB bias at the window's lowest ones)
    min_averages: float = 2.0       # fewer effective averages: the window's coherence is
    #                                 biased towards 1 (one segment always gives 1)
    f_min_hz: float = 0.15          # the grid: log-spaced, as CIFER's chirp-z
    f_max_hz: float = 4.0           # below the 5 Hz recording filter and Nyquist 10 Hz
    n_freq: int = 120
    usable_coherence: float = 0.6   # CIFER's rule: gamma^2 >= 0.6 for use
    reliable_coherence: float = 0.8  # drawn as reliable / used for the bandwidth
    lead_s: float = 6.0             # record: this much before the sweep's start (the first,
    #                                 slowest cycles then sit inside the first windows' flat
    #                                 part, not in their taper) ...
    tail_s: float = 8.0             # ... and after its end (the response dies out)


@dataclass(frozen=True)
class FitSettings:
    """Transfer-function fits scored by the CIFER cost J (Tischler & Remple ch. 11)."""
    n_points: int = 20              # J is defined over ~20 log-spaced frequencies
    phase_weight: float = 0.01745   # W_p: a degree of phase as heavy as 0.1325 dB
    f_min_hz: float = 0.2           # fit band, Hz
    f_max_hz: float = 2.5
    min_points: int = 16            # usable grid frequencies a fit needs in its band ...
    min_band_ratio: float = 3.0     # ... spanning at least this factor in frequency
    max_delay_s: float = 0.5        # equivalent time delay searched in [0, this]
    good_cost: float = 100.0        # J <= 100: acceptable; <= 50: indistinguishable
    excellent_cost: float = 50.0
    max_cr_percent: float = 20.0    # Cramer-Rao bound above 20 % of the value: not identified


@dataclass(frozen=True)
class ModalSettings:
    """Output-only modal analysis: SSI-COV with a stabilisation diagram (Peeters & De
    Roeck 1999), per channel group (groups.py), bootstrap bounds (oma.py). Measured on
    the simulator's powered cruise (bench/bench_frequency.py, docs/FREQUENCY.md)."""
    band_hz: tuple = (0.4, 5.0)     # structural modes live here; below are the rigid ones
    highpass_hz: float = 0.2        # removes the rigid-body drift before the covariances
    #                                 (its Butterworth poles, run both ways, sit under mode
    #                                 7's bell: 0.25 matched 150 and found 14 false modes
    #                                 over 36 seeds, 0.2 160 and 9, 0.15-0.18 alike;
    #                                 docs/FREQUENCY.md "Modes now")
    block_rows: int = 40            # i: lags in the Toeplitz matrix (2 s at 20 Hz: > two
    #                                 periods of the slowest mode, 0.56 Hz)
    orders: tuple = tuple(range(4, 81, 2))   # model orders of the stabilisation diagram
    stable_freq: float = 0.02       # consecutive orders agree within 2 % in frequency ...
    stable_damping: float = 0.2     # ... within 20 % (absolute 0.005) in damping ...
    stable_mac: float = 0.05        # ... and 1 - MAC <= 0.05 in shape
    max_damping: float = 0.35       # poles more damped are not structural modes here
    min_stable: int = 5             # a mode: seen stable at >= this many orders
    cluster_freq: float = 0.02      # stable poles within 2 % are one mode
    prewhiten: int = 0              # differences taken before the SSI (2 found a few more
    #                                 modes and seven times the false ones: measured)
    whiten_slope: float = -3.0      # a group whose spectrum falls faster than f^-3 over the
    #                                 band is differenced once more first (modes.
    #                                 spectral_slope): the loads' colour moves heavily
    #                                 damped modes (COLOUR_BIAS) and SSI fits it with
    #                                 spurious poles. The simulator's wing gauges' sum
    #                                 falls as f^-3.8, the other groups f^-1.2 to -2.4
    segment_s: float = 60.0         # bootstrap: the record in blocks of this length (30 s:
    #                                 as many modes, twice the false ones: measured)
    bootstrap: int = 40             # resamples of the segments' covariances for the bounds
    harmonic_damping: float = 0.06  # a pole at a pedalling multiple damped less: the line
    #                                 (or what its removal left, a band 0.1-0.2 Hz wide) ...
    harmonic_tolerance: float = 0.05  # ... within 5 % of the multiple (the cadence wanders
    #                                   a few per cent [seed II])
    harmonic_band_hz: float = 0.08  # a pole this near a line is the line's, whatever its
    #                                 damping (what the removal leaves: 1.94-2.10 Hz on
    #                                 20-minute records, made stable by their length)
    pedal_band_hz: tuple = (1.5, 2.6)  # where a pilot pedals [seed II: "about 2 Hz"]
    table4_tolerance: float = 0.15  # the nearest Table 4 mode within 15 %
    short_lag_rows: int = 28        # a second SSI pass with this many block rows (1.4 s
    #                                 of lags; 0: none), modes.short_lag_pass: where a
    #                                 20 %-damped mode's correlations still stand above
    #                                 their noise. Measured (FREQUENCY.md "Modes now"),
    #                                 five-minute cruises, matched / not true, seeds with
    #                                 the goal: seeds 0-23 87 / 10, 13 of 24 (SSI alone
    #                                 79 / 8, 9). 24 or 34 rows: no better; longer lags
    #                                 (decimated): worse
    short_lag_max_hz: float = 5.0   # ... its band up to this
    short_lag_min_support: float = 0.95  # ... its modes found in this share of the
    #                                      resamples (0.85 as SSI's: 61 / 12, 7 of 16)
    ml_pass: int = 1                # 1: the spectral-fit pass (mlpass.py) adds its modes
    #                                 where the SSI passes have none (`ledl modes
    #                                 --no-spectral-fit`: without). Over 36 seeds with the
    #                                 pedalling's regression removal (unclipped cadence):
    #                                 the goal on 28 (26 without), matched 160 (150),
    #                                 false 9 (9)
    ml_segment_s: float = 30.0      # ... its Welch segments (0.033 Hz bins, 19 in five
    #                                 minutes at 50 % overlap; 20 or 40 s: no better)
    ml_min_share: float = 0.1       # ... its modes carry this share of the group's spectra
    #                                 (0.2, 0.3: the same modes)
    ml_max_damping_cv: float = 0.5  # ... with a damping bound at most this share of it
    #                                 (0.75: two modes more, the same seeds)

# the defaults, made once (a default argument is evaluated once anyway: these name it)
RESPONSE = ResponseSettings()
FIT = FitSettings()
MODAL = ModalSettings()
