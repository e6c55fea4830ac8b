"""Quality tests over arrays (QARTOD style) and the verdict per manoeuvre: a saturated
channel, a gap, a dead sensor or a mark with no input each get the matching verdict and
say why; a clean flight's rudder doublets are usable for estimation."""
import numpy as np
import pytest

import dayflights as flightgen
from ledl.analysis.manoeuvres import verdicts as q
from ledl.analysis.flightdata import load_flight
from ledl.analysis.manoeuvres.table import analyse

RUDDER = [n for n, _ in flightgen.CHANNELS].index("rudder")
GYRO1 = [n for n, _ in flightgen.CHANNELS].index("gyro1")


def test_saturation_flags_the_rails_not_the_fill():
    c = np.array([0, 1, 2048, 4094, 4095, 4095, -32768])
    assert q.saturation_test(c).tolist() == [True, False, False, False, True, True, False]


def test_flat_line_finds_a_stuck_sensor():
    x = np.r_[np.sin(np.arange(50)), np.full(30, 3.0), np.sin(np.arange(20))]
    flags = q.flat_line_test(x, tolerance=0.0, n=20)
    assert flags[50:80].all() and not flags[:49].any() and not flags[81:].any()
    assert not q.flat_line_test(x, 0.0, 200).any()


def test_band_fraction_and_snr():
    t = np.arange(0, 20, 0.05)
    assert q.band_fraction(np.sin(2 * np.pi * 1.0 * t), 20) > 0.95
    assert q.band_fraction(np.sin(2 * np.pi * 6.0 * t), 20) < 0.05
    rng = np.random.default_rng(1)
    noise = rng.normal(0, 0.1, t.size)
    assert q.response_snr(noise) < 2
    assert q.response_snr(np.sin(2 * np.pi * 0.3 * t) + noise) > 5


def _judged(tmp_path, samples, marks, calibrated=True, gaps=()):
    path = flightgen.write(tmp_path / "f.h5", samples, marks=marks, gaps=gaps,
                           calibrated=calibrated)
    return analyse(load_flight(path))


@pytest.mark.parametrize("calibrated", [True, False])
def test_clean_rudder_doublets_are_for_estimation(tmp_path, calibrated):
    samples, truth = flightgen.model_counts("day", seed=0)
    found = _judged(tmp_path, samples, truth["marks"], calibrated)
    doublets = [m for m in found if m.type == "rudder_doublet"]
    assert len(doublets) == 2 and all(m.verdict == "estimation" for m in doublets), \
        [(m.verdict, m.reasons) for m in doublets]
    assert all(m.verdict in ("estimation", "qualitative") for m in found)
    assert all(m.reasons for m in found if m.verdict != "estimation")


@pytest.mark.parametrize("calibrated", [True, False])
def test_a_saturated_channel_means_refly(tmp_path, calibrated):
    samples, truth = flightgen.model_counts("day", seed=0)
    # the rudder potentiometer mounted off centre: its +5 deg hits the ADC's top rail
    samples[:, RUDDER] = np.minimum(samples[:, RUDDER] + 1800, 4095)
    found = _judged(tmp_path, samples, truth["marks"], calibrated)
    first = found[0]
    assert first.type == "rudder_doublet"
    assert first.verdict == "refly"
    assert any("rudder saturated" in r for r in first.reasons), first.reasons


def test_a_gap_inside_a_manoeuvre_means_refly(tmp_path):
    samples, truth = flightgen.model_counts("day", seed=0)
    found = _judged(tmp_path, samples, truth["marks"], gaps=[(58.0, 30)])
    aileron = next(m for m in found if m.type == "aileron_doublet")
    assert aileron.verdict == "refly"
    assert any("lost" in r and "inside the manoeuvre" in r for r in aileron.reasons)
    others = [m for m in found if m is not aileron]
    assert not any("lost" in r for m in others for r in m.reasons)


def test_a_mark_with_no_input_means_refly(tmp_path):
    samples, truth = flightgen.model_counts("day", seed=0)
    found = _judged(tmp_path, samples, truth["marks"] + [300.0])
    last = found[-1]
    assert (last.type, last.verdict) == ("mark", "refly")
    assert any("no control input" in r for r in last.reasons)


def test_a_dead_gyro_means_refly(tmp_path):
    samples, truth = flightgen.model_counts("day", seed=0)
    samples[:, GYRO1] = 2048  # disconnected, stuck at mid-scale
    found = _judged(tmp_path, samples, truth["marks"], calibrated=False)
    doublet = found[0]
    assert doublet.verdict == "refly"
    assert any("gyro1 flat" in r for r in doublet.reasons)


def test_too_little_excitation_is_qualitative(tmp_path):
    samples, truth = flightgen.model_counts("day", seed=0)
    # a timid pilot: the rudder moved a third as far
    trim = np.median(samples[:, RUDDER])
    samples[:, RUDDER] = trim + (samples[:, RUDDER] - trim) / 3
    found = _judged(tmp_path, samples, truth["marks"])
    doublet = found[0]
    assert doublet.type == "rudder_doublet" and doublet.verdict == "qualitative"
    assert any("too little excitation" in r for r in doublet.reasons)


# --- across the matrix's conditions (seed Table 5: 15 and 18 mph and between) ----------
def _flown(tmp_path, speed, powered, seed):
    """A calibrated `day` flight at a trim speed (`--param airframe.speed=...`), gliding
    or pedalling (`--param pilot.powered=...`)."""
    from ledlmodel import Params, scenario_source
    from reference import reference_samples

    src = scenario_source("day", seed=seed, powered=powered,
                          params=Params().with_flat({"airframe.speed": speed}))
    samples = reference_samples(src.next_ticks(int(round(src.seconds * src.tick_hz))))
    marks = [t / src.tick_hz for t in src.event_marks]
    return _judged(tmp_path, samples, marks)


@pytest.mark.parametrize("speed, powered, seed", [(6.7, False, 2), (6.7, True, 1)])
def test_rudder_inputs_are_for_estimation_in_every_condition(tmp_path, speed, powered, seed):
    # Table 5's columns: the pilot's trim corrections before an input are part of the
    # measured input the fit is driven by, and the pedalling line is no response: neither
    # may leave a column empty (issue 24; bench/verdict_matrix.py for all of them)
    found = _flown(tmp_path, speed, powered, seed)
    rudder = [m for m in found if m.type in ("rudder_doublet", "rudder_sweep", "steady_turn")]
    assert len(rudder) == 4
    assert all(m.verdict == "estimation" for m in rudder), [(m.type, m.reasons) for m in rudder]


def test_corrections_as_large_as_the_input_mean_trim_not_steady(tmp_path):
    samples, truth = flightgen.model_counts("day", seed=0)
    first = truth["marks"][0]
    # the pilot pumping the rudder +-3 deg at 0.5 Hz through the 5 s before the doublet
    i0, i1 = int((first - 5) * 20), int(first * 20)
    t = np.arange(i1 - i0) / 20
    per_deg = 4096 / 3.3 * 0.075                       # rudder pot: 0.075 V per degree
    samples[i0:i1, RUDDER] += np.round(3 * per_deg * np.sin(2 * np.pi * 0.5 * t)).astype(
        np.int16)
    found = _judged(tmp_path, samples, truth["marks"])
    doublet = next(m for m in found if abs(m.start - first) < 0.1)   # (the pumping is
    assert doublet.type == "rudder_doublet" and doublet.verdict == "qualitative"  # found too)
    assert any("trim not steady: rudder corrections" in r for r in doublet.reasons)


def test_a_response_lost_in_noise_is_qualitative(tmp_path):
    samples, truth = flightgen.model_counts("day", seed=0)
    rng = np.random.default_rng(3)
    # a yaw gyro whose noise is ten times the doublet's response
    samples[:, GYRO1] = 2048 + np.round(rng.normal(0, 400, len(samples))).astype(np.int16)
    found = _judged(tmp_path, samples, truth["marks"])
    doublet = found[0]
    assert doublet.type == "rudder_doublet" and doublet.verdict == "qualitative"
    assert any("poor response SNR: yaw rate" in r for r in doublet.reasons), doublet.reasons
