"""The flight page's sections, a module each (docs/REPORT.md "Adding a section"):

    overview.py   heading, summary, manoeuvre table, strip chart, a figure per manoeuvre
    estimate.py   the stability derivatives `ledl estimate` saved with the flight
    spectra.py    power spectra and the seed's Table 4 modes

Each is `section(ctx) -> Section | None`; flight.py lists them in page order.
"""
