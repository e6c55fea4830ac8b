"""The frequency domain of a flight: what the sweeps and the structure say (issue 23;
docs/FREQUENCY.md).

    settings.py      the tuning numbers, apart from the algorithms (ResponseSettings,
                     FitSettings, ModalSettings)
    response.py      a frequency response as plain data (FrequencyResponse)
    composite.py     composite responses from several windows, coherence, random error
    rational.py      linear rational fits (Sanathanan-Koerner): the fits' starts
    tffit.py         low-order transfer functions with a delay, CIFER cost J, bounds
    levmar.py        bounded Levenberg-Marquardt, the fits' minimiser
    sweeps.py        a flight's rudder and elevator sweeps: responses, fits, bandwidth
    rigid.py         the sweeps' Dutch roll and short period against other eigenvalues
    ssi.py           SSI-COV on arrays (correlations, Toeplitz, poles per order)
    stabilisation.py the stabilisation diagram and its clusters
    groups.py        the strain gauges and gyros combined into channel families
    oma.py           the modal identification: diagram, clusters, bootstrap bounds
    evidence.py      which clusters are modes: the evidence the record gives
    mlfit.py         a spectral matrix fitted with modal terms (variable projection)
    mlpass.py        that fit on a channel group, from SSI's clusters: its modes
    harmonics.py     pedalling: found, reported as harmonics, taken out
    modes.py         a flight's structural modes (`ledl modes`)
    plots.py         Bode pages and the stabilisation diagram
    output.py        text and JSON of both commands
    spectra.py       Welch spectra of the strain-gauge and rate channels; Table 4

May import: the shared analysis helpers, manoeuvres (which sweeps, their verdicts).
"""
from ...errors import LedlError


class FrequencyError(LedlError):
    """A flight or request the frequency analysis cannot work with."""
