"""The frequency domain of a flight: what the sweeps and the structure say.

    spectra.py   Welch spectra of the strain-gauge and rate channels; the peaks nearest
                 the seed's Table 4 structural modes

Coming here (issue 23): frequency responses of each sweep with coherence and random
error, transfer-function fits scored by the CIFER cost, structural modes with damping
from output-only modal analysis. Results as plain data (frequency, complex response,
coherence, random error, the input and output names), settings apart from algorithms.

May import: the shared analysis helpers, manoeuvres (which sweeps, their verdicts).
"""
