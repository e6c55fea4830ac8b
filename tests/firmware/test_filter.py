# Filter properties on the unix port: DC gain, -3 dB point, step, limit cycles, overflow.
import array
import math
from mpytest import run
from ledlfw.filter import filter_init, filter_step, decimate, cutoff_hz, group_delay_s, ALPHA

FS = 200


def _run(samples):
    """Filter a single channel; return the rounded output after every sample."""
    word = bytearray(2)  # the ADC's word for input 0
    one = bytearray([0])  # channel 0 reads input 0
    state = array.array("i", [0])
    out = array.array("H", [0])
    word[0], word[1] = samples[0] & 255, samples[0] >> 8
    filter_init(state, word, 0, one, 1)
    ys = []
    for x in samples:
        word[0], word[1] = x & 255, (x >> 8) & 255
        filter_step(state, word, 0, one, 1)
        decimate(out, 0, state, 1)
        ys.append(out[0])
    return ys


def _gain(freq):
    n = int(FS * 12)
    xs = [int(2048 + 1500 * math.sin(2 * math.pi * freq * i / FS)) for i in range(n)]
    ys = _run(xs)[n // 2:]  # after the transient
    return (max(ys) - min(ys)) / (max(xs) - min(xs))


def test_dc_gain_is_one_for_every_level():
    for level in (0, 1, 7, 2047, 2048, 3001, 4094, 4095):
        ys = _run([level] * 400)
        assert ys[-1] == level, (level, ys[-1])


def test_minus_3db_point_within_5hz_tolerance():
    g5 = _gain(5.0)
    assert 0.66 < g5 < 0.75, g5  # 1/sqrt(2) = 0.707 at the cutoff
    fc = cutoff_hz(FS, ALPHA)
    assert abs(fc - 5.0) <= 0.3, fc
    # the measured gain brackets the cutoff: above -3 dB at 4.7 Hz, below at 5.3 Hz
    assert _gain(4.7) > 0.707 > _gain(5.3)


def test_group_delay_matches_documented_value():
    assert abs(group_delay_s(FS, ALPHA) - 0.0296) < 0.0005
    # a slow ramp comes out delayed by the group delay
    xs = [1000 + i for i in range(2000)]
    ys = _run(xs)
    lag_samples = xs[1500] - ys[1500]
    assert abs(lag_samples / FS - group_delay_s(FS, ALPHA)) < 0.006, lag_samples


def test_step_response_single_pole():
    ys = _run([0] * 10 + [4000] * 200)
    # single pole: 63 % after about 1/ln(1/(1-alpha)) = 6.4 samples
    k = next(i for i, y in enumerate(ys) if y >= 0.632 * 4000) - 10
    assert 5 <= k <= 8, k
    assert all(ys[i] <= ys[i + 1] for i in range(len(ys) - 1))  # no overshoot
    assert ys[-1] == 4000


def test_no_limit_cycle_on_constant_input():
    for level in (1, 1234, 4095):
        ys = _run([0] * 5 + [level] * 2000)
        tail = ys[-500:]
        assert min(tail) == max(tail) == level, (level, min(tail), max(tail))


def test_no_overflow_on_full_scale_steps():
    xs = ([0] * 50 + [4095] * 50) * 20
    ys = _run(xs)
    assert min(ys) >= 0 and max(ys) <= 4095
    assert ys[-1] == 4095 or ys[-1] > 4000


def test_out_of_range_inputs_are_clamped():
    ys = _run([65535] * 50)  # an int16 -1 from a broken source
    assert ys[-1] == 0
    ys = _run([5000] * 200)
    assert ys[-1] == 4095


run(globals())


def test_viper_arithmetic_is_the_declared_coefficient():
    # The flight header states alpha = ALPHA_NUM / 2**ALPHA_SHIFT; the viper pass must do
    # exactly that arithmetic (a literal written next to the constant could drift from it).
    from ledlfw.filter import ALPHA_NUM, ALPHA_SHIFT, Q_BITS
    xs = [0] * 3 + [4095] * 40 + [1234] * 40 + [17] * 20
    word = bytearray(2)
    one = bytearray([0])
    state = array.array("i", [0])
    y = 0
    for x in xs:
        word[0], word[1] = x & 255, x >> 8
        filter_step(state, word, 0, one, 1)
        y = y + ((((x << Q_BITS) - y) * ALPHA_NUM) >> ALPHA_SHIFT)
        assert state[0] == y, (x, state[0], y)
    assert ALPHA == ALPHA_NUM / (1 << ALPHA_SHIFT)
