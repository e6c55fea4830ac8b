"""The campaign across flights (issue 24): the catalogue of every flight, manoeuvre,
verdict and estimate (an SQLite index of the flight files, never a second copy of their
data), the test plan and its derived status, roll-ups of estimates across flights.

Sits beside analysis: may import analysis (every room), store, vocab, formats, errors;
only cli imports it.
"""
