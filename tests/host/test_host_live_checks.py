"""The pre-flight checks (ledl.live.checks) as pure functions over arrays: each fault
it is meant for is caught, and healthy channels (noise about a level, a control moved
smoothly) pass, over many seeds."""
import numpy as np
import pytest

from ledl.live import checks as ck
from ledl.live.checks import Flag

FS = 20.0


def _filtered_noise(rng, n, raw_rms, level=2048.0):
    """About what the logger records at rest: raw noise through its 5 Hz pole, 20 Hz."""
    raw = level + rng.standard_normal(n * 10) * raw_rms
    y = np.empty_like(raw)
    acc = raw[0]
    for i, v in enumerate(raw):
        acc += (v - acc) * 37 / 256
        y[i] = acc
    return np.rint(y[::10])


def _control(rng, first=+900.0, second=-900.0, n=400, at=60):
    """A control moved by the ground crew: centre, first end, other end, centre."""
    t = np.arange(n) / FS
    knots_t = np.array([0, 1.0, 1.0, 2.0, 1.0, 1.0]).cumsum() + at / FS
    knots_v = np.array([0, 1, 1, -1, -1, 0], float)
    shape = np.interp(t, knots_t, knots_v)
    x = np.where(shape >= 0, shape * first, -shape * second)
    return 2048 + x + _filtered_noise(rng, n, 1.5, 0.0)


@pytest.mark.parametrize("seed", range(6))
def test_healthy_channels_pass_everything(seed):
    rng = np.random.default_rng(seed)
    for raw_rms in (1.5, 3.0, 4.0):
        x = _filtered_noise(rng, 200, raw_rms, level=rng.uniform(300, 3800))
        for result in (ck.flat_line(x, FS), ck.saturated(x, FS), ck.noise(x),
                       ck.spikes(x), ck.drift(x, FS)):
            assert result.flag == Flag.GOOD, (raw_rms, result)
    gaps = np.zeros(200, int)
    assert ck.frame_drops(gaps, np.arange(200)).flag == Flag.GOOD
    vref = _filtered_noise(rng, 200, 0.5, level=3103)
    assert ck.within_tolerance(vref, 3103.0, 31.0).flag == Flag.GOOD
    x = _control(rng)
    assert ck.noise(x).flag == Flag.GOOD and ck.still_drift(x, FS).flag == Flag.GOOD
    move = ck.find_movement(x, 1000.0, FS)
    assert move is not None and move.first_sign == +1 and move.span > 1700
    others = {"elevator": _filtered_noise(rng, 400, 1.5), "gyro1": _filtered_noise(rng, 400, 3)}
    results = ck.control_check(x, others, move, 1000.0, +1)
    assert ck.worst(results) == Flag.GOOD, results


def test_stuck_channel_is_a_flat_line():
    x = np.full(200, 2055.0)
    r = ck.flat_line(x, FS)
    assert r.flag == Flag.FAIL and r.value == pytest.approx(10.0)


def test_saturated_channel():
    x = np.full(200, 4095.0)
    assert ck.saturated(x, FS).flag == Flag.FAIL
    x = _filtered_noise(np.random.default_rng(1), 200, 1.5, 1.0)  # at the bottom rail
    assert ck.saturated(x, FS).flag == Flag.FAIL


def test_noisy_channel():
    rng = np.random.default_rng(2)
    x = _filtered_noise(rng, 200, 25.0)
    assert ck.noise(x).flag == Flag.FAIL


def test_one_spike_is_suspect_two_fail():
    rng = np.random.default_rng(3)
    x = _filtered_noise(rng, 200, 1.5)
    x[50] += 200
    assert ck.spikes(x).flag == Flag.SUSPECT
    x[120] -= 300
    assert ck.spikes(x).flag == Flag.FAIL


def test_drift_and_reference_out_of_tolerance():
    rng = np.random.default_rng(4)
    t = np.arange(200) / FS
    x = _filtered_noise(rng, 200, 1.5) + 5.0 * t
    assert ck.drift(x, FS).flag == Flag.FAIL
    vref = _filtered_noise(rng, 200, 0.5, level=3103 + 60)
    assert ck.within_tolerance(vref, 3103.0, 31.0).flag == Flag.FAIL
    ctrl = _control(rng) + 5.0 * np.arange(400) / FS
    assert ck.still_drift(ctrl, FS).flag == Flag.FAIL


def test_frames_dropped_by_the_sampler_fail_lost_on_the_line_only_suspect():
    idx = np.arange(200)
    gaps = np.zeros(200, int)
    gaps[100:] = 8
    assert ck.frame_drops(gaps, idx).flag == Flag.FAIL
    gaps[100:] = 1  # one frame in 200: a hiccup, not yet a failure
    assert ck.frame_drops(gaps, idx).flag == Flag.SUSPECT
    keep = np.ones(200, bool)
    keep[::8] = False  # 12 % of packets never arrived, the logger dropped none
    assert ck.frame_drops(np.zeros(keep.sum(), int), idx[keep]).flag == Flag.SUSPECT


def test_reversed_control_moves_the_wrong_way_first():
    rng = np.random.default_rng(5)
    x = 4095 - _control(rng)
    move = ck.find_movement(x, 1000.0, FS)
    res = {r.test: r for r in ck.control_check(x, {}, move, 1000.0, +1)}
    assert res["sign"].flag == Flag.FAIL and res["span"].flag == Flag.GOOD


def test_stuck_or_short_control():
    rng = np.random.default_rng(6)
    assert ck.find_movement(np.full(400, 2048.0), 1000.0, FS) is None
    assert ck.control_check(np.full(400, 2048.0), {}, None, 1000.0, +1)[0].flag == Flag.FAIL
    short = _control(rng, first=+300, second=-300)  # a control that is obstructed
    move = ck.find_movement(short, 1000.0, FS)
    res = {r.test: r for r in ck.control_check(short, {}, move, 1000.0, +1)}
    assert res["span"].flag == Flag.FAIL and res["span"].value == pytest.approx(600, abs=10)
    tiny = _control(rng, first=+100, second=-100)  # hardly moved: not a movement at all
    assert ck.find_movement(tiny, 1000.0, FS) is None


def test_crosstalk_names_the_channel_that_moved_with_it():
    rng = np.random.default_rng(7)
    x = _control(rng)
    follower = 2048 + (x - 2048) * 0.1 + _filtered_noise(rng, 400, 1.5, 0.0)
    move = ck.find_movement(x, 1000.0, FS)
    res = {r.test: r for r in ck.control_check(
        x, {"aileron": follower, "gyro1": _filtered_noise(rng, 400, 3.0)}, move, 1000.0, +1)}
    assert res["crosstalk"].flag == Flag.FAIL and "aileron" in res["crosstalk"].text
    assert "gyro1" not in res["crosstalk"].text


def test_a_movement_in_progress_waits_for_the_return():
    rng = np.random.default_rng(8)
    x = _control(rng)[:150]  # cut before it is back at centre
    assert ck.find_movement(x, 1000.0, FS) is None


def test_a_check_that_starts_during_a_movement_finds_the_next_whole_one():
    # the prompt came late (a slow machine, or a crew that started early): the window
    # opens with the control held at its first end, then back to centre, then a whole
    # movement; the half movement's end level is not a rest it must come back to
    rng = np.random.default_rng(9)
    x = np.concatenate([_control(rng, n=400, at=20), _control(rng, n=400, at=60)])
    start = int((20 / FS + 1.5) * FS)  # inside the hold at the first end
    x = x[start:]
    move = ck.find_movement(x, 1000.0, FS)
    assert move is not None and move.first_sign == +1
    assert move.start >= 400 - start  # the second, whole movement
    res = {r.test: r for r in ck.control_check(x, {}, move, 1000.0, +1)}
    assert all(r.flag == Flag.GOOD for r in res.values()), res


def test_worst_flag():
    r = [ck.Result("a", Flag.GOOD, 0, ""), ck.Result("b", Flag.SUSPECT, 0, ""),
         ck.Result("c", Flag.NOT_EVALUATED, 0, "")]
    assert ck.worst(r) == Flag.SUSPECT
    assert ck.worst([ck.Result("c", Flag.NOT_EVALUATED, 0, "")]) == Flag.NOT_EVALUATED


def test_frames_lost_on_the_way_do_not_make_spikes_noise_or_drift():
    rng = np.random.default_rng(9)
    x = _control(rng)
    index = np.arange(len(x))
    keep = rng.random(len(x)) > 0.2  # a fifth of the frames never arrived
    xs, idx = x[keep], index[keep]
    assert ck.spikes(xs).flag >= Flag.SUSPECT  # read as neighbours, the ramps jump
    assert ck.spikes(xs, index=idx).flag == Flag.GOOD
    assert ck.noise(xs, index=idx).flag == Flag.GOOD
    assert ck.still_drift(xs, FS, index=idx).flag == Flag.GOOD
    t = index / FS
    walk = _filtered_noise(rng, 400, 1.5) + 2.0 * t
    r = ck.drift(walk[keep], FS, index=idx)
    assert r.flag == Flag.FAIL and abs(r.value - 2.0) < 0.2
