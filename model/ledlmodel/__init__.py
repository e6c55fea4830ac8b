"""A Light Eagle flight model for the simulator (issue 4).

The simulator server uses three names:

* ``scenario_names()``: the scenarios ``ledl sim --scenario NAME`` accepts.
* ``scenario_source(name, seed=0, seconds=None, axes=None)``: a signal source with
  ``n_channels`` (16), ``tick_hz`` (200), ``next_ticks(n)`` -> (n, 16) '<i2' ADC counts in
  the default channel table order, ``write_truth(path)`` (HDF5) and ``event_marks``
  (tick indices of manoeuvre starts).
* ``calibration(logger_id=None)``: channel name -> dict(units, counts_per_unit,
  offset_counts) of that logger's sensors (``sensors.parts``; None: nominal).

``scenario_source("calibration", logger_id=N)`` is the ground calibration run
(``rig.py``): it also writes the crew's calibration sheet (``write_sheet(path)``).
``nominal_calibration.toml`` beside this file is the sensors' datasheet calibration
as a host calibration file (docs/CALIBRATION.md); ``nominal.py`` makes it.

See docs/FLIGHTMODEL.md for the equations, parameters and the truth file.
"""

from .params import Params
from .scenarios import ground_scenario_names, scenario_names
from .sensors import calibration
from .source import FlightSource, scenario_source

__all__ = ["Params", "FlightSource", "calibration", "ground_scenario_names",
           "scenario_names", "scenario_source"]
