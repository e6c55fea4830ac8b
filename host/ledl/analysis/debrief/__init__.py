"""The evening debrief pack (docs/REPORT.md): a page per flight and a day page, the
figures as PNGs beside them.

    report.py    `build_report(path, out)`: the flights of a file, dump or folder -> pages
    flight.py    a flight's page: SECTIONS in order, the context they share
    sections/    the flight page's sections, a module each: section(ctx) -> Section
    section.py   Section, FigureJob, FlightContext: what a section gets and returns
    render.py    the one renderer: sections and figures on every core; pages written whole
    day.py       the day page
    markup.py    HTML: style sheet, escaping, page frame, verdict badges, manoeuvre rows
    plots.py     one small function per figure, panels configured by tables

May import every analysis room (it shows what they found) and store (to convert a dump
it is given); no room imports the debrief.
"""
