"""Manoeuvres found on flight-model flights: every one the scenario flew, with its type,
starting within 0.5 s of the truth, none in the trimmed stretches; marks with no input
are listed as such. The truth is only compared against, never given to the finder."""
import h5py
import numpy as np
import pytest

import dayflights as flightgen
from ledl.analysis.flightdata import load_flight
from ledl.analysis.manoeuvres.find import find_manoeuvres, running_median, noise_level
from ledl.analysis.manoeuvres.table import analyse, annotate

TOLERANCE_S = 0.5


def _find(fl):
    return find_manoeuvres(fl.time, fl.channels, fl.units, fl.marks, fl.axes, fl.rate_hz)


def _check_against(found, truth):
    assert [m.type for m in found] == [name for _, name in truth], \
        [(round(m.start, 2), m.type) for m in found]
    for m, (t0, name) in zip(found, truth):
        assert abs(m.start - t0) <= TOLERANCE_S, (name, m.start, t0)
        assert m.end > m.start


def test_day_flight_downloaded_through_the_simulator(day_download):
    folder, h5, truth_path = day_download
    truth = flightgen.truth_manoeuvres(truth_path)
    assert len(truth) == 8
    fl = load_flight(h5)
    _check_against(_find(fl), truth)
    # ledl download stored the same table in the flight file (the convert hook)
    with h5py.File(h5, "r") as f:
        starts = f["manoeuvre_start_time"][:]
        types = [t.decode() for t in f["manoeuvre_type"][:]]
        verdicts = {v.decode() for v in f["manoeuvre_verdict"][:]}
        assert f["manoeuvre_end_time"].dims[0][0].name == "/manoeuvre"
    assert types == [n for _, n in truth]
    assert np.allclose(starts, [t for t, _ in truth], atol=TOLERANCE_S)
    assert verdicts <= {"estimation", "qualitative", "refly"}


@pytest.mark.parametrize("seed", [0])
@pytest.mark.parametrize("calibrated", [True, False])
def test_found_from_the_inputs_alone_without_marks(tmp_path, seed, calibrated):
    # Known limit (docs/REPORT.md): without marks, a manoeuvre begun while the pilot is
    # still recovering from the last one can merge with it (seed 3: the turn's recovery
    # runs into the rudder sweep). With the marks every seed tried is right.
    path, truth = flightgen.day_flight(tmp_path / "f.h5", seed=seed, calibrated=calibrated,
                                       with_marks=False)
    fl = load_flight(path)
    assert fl.marks.size == 0
    want = [(t0, name.replace("-", "_")) for t0, name, _ in truth["manoeuvres"]]
    _check_against(_find(fl), want)


@pytest.mark.parametrize("seed", [1, 2, 3, 8, 11, 15])
@pytest.mark.parametrize("calibrated", [True, False])
def test_found_with_marks_on_other_seeds(tmp_path, seed, calibrated):
    path, truth = flightgen.day_flight(tmp_path / "f.h5", seed=seed, calibrated=calibrated)
    want = [(t0, name.replace("-", "_")) for t0, name, _ in truth["manoeuvres"]]
    _check_against(_find(load_flight(path)), want)


@pytest.mark.parametrize("seconds", [120, 180, 240])
def test_a_flight_cut_short_by_the_landing(tmp_path, seconds):
    # the last manoeuvre is cut off; what was flown of it is still named, and the trim
    # at the end of the flight is still the trim
    samples, truth = flightgen.model_counts("day", seed=2, seconds=seconds)
    fl = load_flight(flightgen.write(tmp_path / "f.h5", samples, marks=truth["marks"]))
    want = [(t0, name.replace("-", "_")) for t0, name, _ in truth["manoeuvres"]]
    _check_against(_find(fl), want)


def test_types_come_from_the_input_shapes_in_engineering_units_and_counts(day_file):
    path, truth = day_file
    found = _find(load_flight(path))
    judged = analyse(path)  # the whole flight at once: found and judged
    assert [(m.type, m.start) for m in judged] == [(m.type, m.start) for m in found]
    assert all(m.verdict in ("estimation", "qualitative", "refly") for m in judged)
    by_type = {m.type: m for m in found}
    assert by_type["dutch_roll"].inputs == ("rudder", "aileron")
    assert by_type["elevator_sweep"].inputs == ("elevator",)
    assert "yaw" in by_type["rudder_doublet"].axes
    assert by_type["steady_turn"].duration > 30
    assert all(m.mark is not None for m in found)  # each starts at its pilot mark


@pytest.mark.parametrize("scenario", ["powered-cruise"])
def test_no_manoeuvre_in_trimmed_flight(tmp_path, scenario):
    samples, _ = flightgen.model_counts(scenario, seed=4)
    fl = load_flight(flightgen.write(tmp_path / "f.h5", samples))
    assert _find(fl) == []


@pytest.mark.parametrize("scenario,kind", [
    ("rudder-doublet", "rudder_doublet"), ("elevator-doublet", "elevator_doublet"),
    ("aileron-doublet", "aileron_doublet"), ("rudder-sweep", "rudder_sweep"),
    ("elevator-sweep", "elevator_sweep"), ("dutch-roll", "dutch_roll")])
def test_each_manoeuvre_flown_alone(tmp_path, scenario, kind):
    # no marks, short flights (the steady-turn scenario is left out: its 40 s hold is
    # most of its 59 s flight, and the trim, a running median, takes it for the trim)
    samples, truth = flightgen.model_counts(scenario, seed=7)
    fl = load_flight(flightgen.write(tmp_path / "f.h5", samples, calibrated=True))
    found = _find(fl)
    assert [m.type for m in found] == [kind]
    assert abs(found[0].start - truth["manoeuvres"][0][0]) <= TOLERANCE_S


def test_a_mark_with_no_input_is_listed_as_a_mark(tmp_path):
    samples, truth = flightgen.model_counts("day", seed=0)
    marks = truth["marks"] + [300.0]  # pressed in the last trimmed stretch, nothing flown
    fl = load_flight(flightgen.write(tmp_path / "f.h5", samples, marks=marks))
    found = _find(fl)
    assert [m.type for m in found][-1] == "mark"
    assert found[-1].start == pytest.approx(300.0) and found[-1].inputs == ()


def test_the_table_goes_into_the_flight_file_atomically(tmp_path):
    path, _ = flightgen.day_flight(tmp_path / "flight-001.h5", seed=1)
    before = set(h5py.File(path, "r"))
    found = annotate(path)
    annotate(path)  # again: replaced, not duplicated
    with h5py.File(path, "r") as f:
        assert len(f["manoeuvre"]) == len(found) == 8
        for col in ("manoeuvre_start_time", "manoeuvre_end_time", "manoeuvre_type",
                    "manoeuvre_verdict"):
            assert f[col].shape == (8,)
        assert f["manoeuvre_start_time"].attrs["units"] == "s"
        assert before <= set(f)
    assert list(tmp_path.iterdir()) == [path]  # no temporary left behind
    fl = load_flight(path)
    assert list(fl.manoeuvres["manoeuvre_type"]) == [m.type for m in found]
    assert fl.channels.keys().isdisjoint(fl.manoeuvres)
    xr = pytest.importorskip("xarray")
    with xr.open_dataset(path, engine="h5netcdf") as ds:  # a CF reader sees a table
        assert ds["manoeuvre_verdict"].dims == ("manoeuvre",)
        assert list(ds["manoeuvre_type"].values) == [m.type for m in found]


def test_helpers_on_arrays():
    x = np.r_[np.zeros(100), np.full(20, 5.0), np.zeros(100)]
    assert np.allclose(running_median(x, 80)[:60], 0)
    rng = np.random.default_rng(0)
    # the 20th percentile of window estimates: robust to motion, ~10 % low on pure noise
    assert noise_level(rng.normal(0, 2.0, 5000)) == pytest.approx(2.0, rel=0.2)
    assert find_manoeuvres(np.arange(0, 10, 0.05), {}) == []
    assert analyse(load_flight_like_empty()) == []


def load_flight_like_empty():
    from ledl.analysis.flightdata import FlightData

    t = np.arange(0, 30, 0.05)
    return FlightData(None, t, {"spare": np.zeros_like(t)}, {"spare": "count"},
                      {"spare": "none"}, np.zeros(0), np.zeros((0, 2)), {"rate_hz": 20.0})
