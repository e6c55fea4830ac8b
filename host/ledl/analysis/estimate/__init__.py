"""`ledl estimate`: stability derivatives from calibrated flights, with honest bounds.

    flight.py        the calibrated flight file -> model signals, manoeuvre windows
    model.py         what the models share: aircraft, condition, state space, discretising
    lateral.py       the seed's lateral-directional equations (rigid, with control lags)
    longitudinal.py  the short period with speed (rigid, with an elevator lag)
    problem.py       manoeuvres + a model -> segments, parameter layout, output error
    filtered.py      the same -> a filter-error problem (gust states, process noise)
    oe.py, fem.py    the engines: output error; filter error (ML with process noise)
    estimator.py     output error, then filter error where the air was not still
    results.py       Table-6-like text, JSON, an HDF5 group; plots.py the fit plots
    run.py           the `ledl estimate` job: requests, checks, saving

docs/ESTIMATION.md has the equations, decisions and measured figures.
"""
from ...errors import LedlError


class EstimateError(LedlError):
    """A flight or request the estimator cannot work with."""


from . import lateral, longitudinal  # noqa: E402  (after EstimateError: they may use it)

AXES = {lateral.NAME: lateral, longitudinal.NAME: longitudinal}
