"""The manoeuvres of a flight and whether they are good enough (docs/REPORT.md).

    departures.py   a control's departures from trim (signal processing)
    find.py         departures named by shape (doublet, sweep, steady turn, step) and
                    grouped into manoeuvres, started at pilot marks
    verdicts.py     QARTOD-style tests over arrays and a verdict per manoeuvre:
                    estimation, qualitative, refly (with the reasons)
    table.py        `analyse(flight)`: found and judged; the manoeuvre table in the HDF5

May import: the shared analysis helpers (flightdata), vocab, formats, errors. The rooms
that use manoeuvres (estimate, frequency, debrief, campaign) import this one.
"""
