"""The evening debrief pack (docs/REPORT.md): a page per flight and a day page, the
figures as PNGs beside them.

    plots.py     one small function per figure, panels configured by tables
    report.py    `build_report(path, out)`: pages of every room's results

May import every analysis room (it shows what they found) and store (to convert a dump
it is given); no room imports the debrief.
"""
