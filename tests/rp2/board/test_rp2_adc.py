# The MCP3208 pair against the bit-level converter models: counts bit for bit.
from mpytest import run
from rp2sim import world
import wiring
from rp2harness import board


def _read(adc, inputs=range(16)):
    """Counts of `inputs` from one read (None if it failed): the words the sampler gets."""
    pos = adc.read()
    if pos < 0:
        return None
    return [adc.buf[pos + 2 * i] | adc.buf[pos + 2 * i + 1] << 8 for i in inputs]


def _levels(pattern):
    for i in range(16):
        world.analog[i] = pattern(i)


def test_sixteen_channels_read_bit_for_bit():
    b, parts = board()
    for pattern in (lambda i: 0, lambda i: 4095, lambda i: 1 << (i % 12),
                    lambda i: 4095 - (1 << (i % 12)), lambda i: (i * 2731) % 4096,
                    lambda i: 0x0AAA if i & 1 else 0x0555):
        _levels(pattern)
        got = _read(b.adc)
        assert got == [pattern(i) for i in range(16)], got


def test_each_chip_answers_for_its_own_inputs():
    b, parts = board()
    b.adc.read()
    assert parts.adc0.conversions == 8 and parts.adc1.conversions == 8


def test_a_channel_table_picks_and_orders_inputs():
    b, parts = board()
    _levels(lambda i: 100 + i)
    b.adc.configure([13, 0, 8, 7, 15])
    conversions = parts.adc0.conversions + parts.adc1.conversions
    assert _read(b.adc, [13, 0, 8, 7, 15]) == [113, 100, 108, 107, 115]
    assert parts.adc0.conversions + parts.adc1.conversions - conversions == 5  # only those


def test_an_absent_converter_fails_the_read():
    wiring.wire()
    world.spi_buses[0] = [p for p in world.spi_buses[0] if p.n != 21]  # unplug ADC1
    world.pins[21].device = None
    from ledlfw.board_rp2 import Rp2Board
    b = Rp2Board()
    assert b.adc.read() == -1
    b.adc.configure(range(8))
    assert b.adc.read() == 0


def test_one_conversion_is_three_bytes_at_one_megahertz():
    b, parts = board()
    n0, t0 = world.spi_bytes, world.us
    b.adc.read()
    assert world.spi_bytes - n0 == 48
    assert world.us - t0 == 16 * 24  # 24 bit times of 1 us each


run(globals())
