"""`ledl estimate`: output-error estimation of the seed's lateral derivatives.

    flight.py    the calibrated flight file -> model signals, manoeuvre windows
    model.py     the seed's lateral-directional equations (rigid, with rudder lag)
    oe.py        the output-error engine (relaxation, least squares, corrected bounds)
    problem.py   manoeuvres + model -> an oe problem; the estimate
    results.py   Table-6-like text, JSON, an HDF5 group, fit plots

docs/ESTIMATION.md has the equations, decisions and measured figures.
"""
from ...errors import LedlError


class EstimateError(LedlError):
    """A flight or request the estimator cannot work with."""
