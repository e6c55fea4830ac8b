"""What the data is for, on downloaded flights (never on a port). One room per job:

    calibration/   engineering units: the calibration file, fitting it from a calibration
                   run, converting counts (ledl calibrate; applied by store on conversion)
    manoeuvres/    the manoeuvres of a flight, found from the controls and judged
                   (estimation / qualitative / refly), and their table in the flight file
    estimate/      parameter estimation: the seed's models, the engines, results
    frequency/     the frequency domain: spectra, frequency responses from the sweeps,
                   transfer-function fits, structural modes
    debrief/       the evening debrief pack: figures and pages of every room's results

and two shared helpers every room may use: flightdata.py (the one flight reader, units
with the numbers) and figures.py (making and saving a figure). Which room may import
which (tests/test_architecture.py enforces it):

    flightdata, figures  <- every room          (they import no room)
    calibration, manoeuvres                     (the shared helpers only)
    estimate, frequency  -> manoeuvres
    debrief              -> every room
    ledl.campaign (beside analysis, the catalogue across flights) -> every room, store

Reads what store writes; pure functions over arrays at the core, I/O at the edges.
"""
