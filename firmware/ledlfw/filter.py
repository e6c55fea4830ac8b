# Fixed-point single-pole low-pass and 20 Hz decimation, one state per channel.
#
#   y += ((x << Q_BITS) - y) * ALPHA_NUM >> ALPHA_SHIFT   (state y in Q12, alpha = 37/256)
#
# At 200 Hz oversampling this is a -3 dB point of 4.979 Hz and a low-frequency group
# delay of (1 - alpha) / alpha = 5.92 samples = 29.6 ms (docs/FORMAT.md, "Sampling").
# The products stay below 2**30, so the same code is exact on the board's 32-bit words.
import micropython
from micropython import const

ALPHA_NUM = const(37)
ALPHA_SHIFT = const(8)
Q_BITS = const(12)
ADC_MAX = const(4095)


# The ADC hands over one little-endian uint16 word per ADC input (buf[pos + 2 * input]);
# channel c of the channel table reads input inputs[c]. Picking the inputs inside the
# filter pass keeps the 200 Hz callback to one viper call.


@micropython.viper
def filter_init(state: ptr32, buf: ptr8, pos: int, inputs: ptr8, n: int):
    # Start the filter at the first sample: no start-up transient.
    for i in range(n):
        j = pos + 2 * int(inputs[i])
        x = buf[j] | (buf[j + 1] << 8)
        if x > 32767:  # a negative int16 from a misbehaving source
            x = 0
        elif x > 4095:
            x = 4095
        state[i] = x << Q_BITS


@micropython.viper
def filter_step(state: ptr32, buf: ptr8, pos: int, inputs: ptr8, n: int):
    for i in range(n):
        j = pos + 2 * int(inputs[i])
        x = buf[j] | (buf[j + 1] << 8)
        if x > 32767:
            x = 0
        elif x > 4095:
            x = 4095
        y = int(state[i])
        # the constants are the declared ones: const() names are inlined by the compiler,
        # so the flight header's filter attributes always describe this arithmetic
        state[i] = y + ((((x << Q_BITS) - y) * ALPHA_NUM) >> ALPHA_SHIFT)


@micropython.viper
def decimate(out: ptr16, base: int, state: ptr32, n: int):
    # Rounded 12-bit counts into out[base : base + n].
    for i in range(n):
        out[base + i] = (int(state[i]) + (1 << (Q_BITS - 1))) >> Q_BITS


@micropython.viper
def copy_bytes(dst: ptr8, dst_off: int, src: ptr8, src_off: int, n: int):
    for i in range(n):
        dst[dst_off + i] = src[src_off + i]


def cutoff_hz(rate_hz, alpha):
    """-3 dB frequency of y += (x - y) * alpha sampled at rate_hz."""
    import math
    c = 1 - alpha * alpha / (2 * (1 - alpha))
    return math.acos(c) * rate_hz / (2 * math.pi)


def group_delay_s(rate_hz, alpha):
    """Low-frequency group delay of the same filter, in seconds."""
    return (1 - alpha) / alpha / rate_hz


ALPHA = ALPHA_NUM / (1 << ALPHA_SHIFT)
