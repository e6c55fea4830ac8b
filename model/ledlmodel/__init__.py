"""A Light Eagle flight model for the simulator (issue 4).

The simulator server uses three names:

* ``scenario_names()``: the scenarios ``ledl sim --scenario NAME`` accepts.
* ``scenario_source(name, seed=0, seconds=None, axes=None)``: a signal source with
  ``n_channels`` (16), ``tick_hz`` (200), ``next_ticks(n)`` -> (n, 16) '<i2' ADC counts in
  the default channel table order, ``write_truth(path)`` (HDF5) and ``event_marks``
  (tick indices of manoeuvre starts).
* ``calibration()``: channel name -> dict(units, counts_per_unit, offset_counts).

See docs/FLIGHTMODEL.md for the equations, parameters and the truth file.
"""

from .params import Params
from .scenarios import scenario_names
from .sensors import calibration
from .source import FlightSource, scenario_source

__all__ = ["Params", "FlightSource", "calibration", "scenario_names", "scenario_source"]
