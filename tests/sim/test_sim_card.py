"""The estimation and frequency-response scenarios, as the debrief's manoeuvre finder sees
them: every input found, named as flown, at its pilot mark, in the mount the flight says,
at Table 5's speeds. Response sizes over seeds: bench/scenario_snr.py."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path[:0] = [str(Path(__file__).parents[1] / "analysis"),
                str(Path(__file__).parents[1] / "e2e")]

import dayflights  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.manoeuvres.table import analyse  # noqa: E402
from ledlmodel import scenario_names, scenario_source  # noqa: E402
from ledlmodel.scenarios import plan  # noqa: E402

CARD = {"rudder-doublets": ("rudder_doublet", "lateral"),
        "elevator-doublets": ("elevator_doublet", "longitudinal"),
        "aileron-doublets": ("aileron_doublet", "lateral"),
        "dutch-roll-doublets": ("dutch_roll", "lateral"),
        "rudder-sweeps": ("rudder_sweep", "lateral"),
        "elevator-sweeps": ("elevator_sweep", "longitudinal")}
SPEEDS = {"rudder-doublets": 6.7, "elevator-doublets": 6.7, "aileron-doublets": 8.9,
          "dutch-roll-doublets": 7.8, "rudder-sweeps": 8.9, "elevator-sweeps": 7.8}


@pytest.mark.parametrize("scenario", list(CARD))
def test_the_finder_names_each_input_at_its_mark(tmp_path, scenario):
    kind, axes = CARD[scenario]
    path, src = dayflights.fly(tmp_path / "f.h5", scenario, seed=4,
                               overrides={"airframe.speed": SPEEDS[scenario]})
    assert src.axes == dict({"lateral": {"gyro1": "z", "gyro2": "x", "accel1": "y",
                                         "accel2": "z"},
                             "longitudinal": {"gyro1": "y", "gyro2": "x", "accel1": "x",
                                              "accel2": "z"}}[axes])
    fl = load_flight(path)
    assert fl.axes["gyro1"] == src.axes["gyro1"]
    found = analyse(path)
    starts = plan(scenario).starts()
    assert [m.type for m in found] == [kind] * len(starts)
    assert np.allclose([m.start for m in found], starts, atol=0.06)
    assert len(starts) >= 2                               # repeats, for joint fits


def test_scenario_list_has_the_card():
    # (each flies in range: test_flightmodel.py::test_counts_in_range, every scenario)
    assert set(CARD) <= set(scenario_names())
    for name in CARD:
        assert scenario_source(name).axes["gyro1"] == {"lateral": "z",
                                                       "longitudinal": "y"}[CARD[name][1]]


def test_powered_cruise_is_five_minutes_of_pedalling_and_its_harmonic():
    src = scenario_source("powered-cruise", seed=2)
    assert src.seconds == 300.0 and src.P.pilot.powered
    c = src.next_ticks(60 * 200).astype(float)[:, 7]           # normal accelerometer
    f = np.fft.rfftfreq(len(c), 1 / 200)
    a = np.abs(np.fft.rfft(c - c.mean()))
    floor = np.median(a[(f > 1) & (f < 5)])
    for line in (2.0, 4.0):                                    # cadence and harmonic
        assert a[(f > 0.93 * line) & (f < 1.07 * line)].max() > 8 * floor
