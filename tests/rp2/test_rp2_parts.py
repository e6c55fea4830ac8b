"""The simulated parts themselves, against their datasheets (CPython runs the same code
that the MicroPython stand-ins use)."""
from hypothesis import given, strategies as st

from ledlsim.parts.mb85rs4mt import ID, SIZE, Mb85rs4mt, SR_BP, SR_WEL
from ledlsim.parts.mcp3208 import Mcp3208


def _txn(chip, data):
    chip.select()
    out = bytes(chip.exchange(b) for b in data)
    chip.deselect()
    return out


def test_mcp3208_answers_the_datasheet_bit_sequence():
    inputs = [0] * 16
    inputs[5] = 0b1010_0110_0101
    adc = Mcp3208(inputs)
    out = _txn(adc, [0x06 | 1, 1 << 6, 0, 0, 0])  # start, SGL, channel 5, two bytes more
    bits = "".join(f"{b:08b}" for b in out)
    start = 5
    assert bits[:start + 5] == "1" * (start + 5)  # high-impedance until sampling ends
    assert bits[start + 5] == "1" and bits[start + 6] == "0"  # sample, null bit
    assert bits[start + 7:start + 19] == "101001100101"  # MSB first
    assert bits[start + 19:start + 30] == "10100110010"[::-1]  # then LSB first, B1..B11
    assert set(bits[start + 30:]) == {"0"}


def test_mcp3208_differential_pairs():
    inputs = [0] * 16
    inputs[2], inputs[3] = 3000, 1000
    adc = Mcp3208(inputs)
    for d, want in ((0b010, 2000), (0b011, 0)):  # CH2-CH3, CH3-CH2 (clamped)
        out = _txn(adc, [0x04 | (d >> 2), (d & 3) << 6, 0])
        assert ((out[1] & 0x0F) << 8) | out[2] == want


@given(st.integers(0, 15), st.integers(0, 4095))
def test_mcp3208_standard_exchange(ch, value):
    inputs = [0] * 16
    inputs[ch] = value
    adc = Mcp3208(inputs, 8 if ch >= 8 else 0)
    c = ch & 7
    out = _txn(adc, [0x06 | (c >> 2), (c & 3) << 6, 0])
    assert ((out[1] & 0x0F) << 8) | out[2] == value and not out[1] & 0x10


def test_fram_rdid_status_and_write_enable():
    f = Mb85rs4mt()
    assert _txn(f, [0x9F, 0, 0, 0, 0])[1:] == ID
    _txn(f, [0x02, 0, 0, 0, 0x55])
    assert f.data[0] == 0 and f.ignored_writes == 1
    _txn(f, [0x06])
    assert _txn(f, [0x05, 0])[1] == SR_WEL
    _txn(f, [0x02, 0, 0, 0, 0x55])
    assert f.data[0] == 0x55 and not f.wel  # WEL cleared by the write
    _txn(f, [0x02, 0, 0, 1, 0x66])
    assert f.data[1] == 0


def test_fram_address_wraps_and_ignores_high_bits():
    f = Mb85rs4mt()
    _txn(f, [0x06])
    _txn(f, [0x02, 0xF7, 0xFF, 0xFF, 1, 2, 3])  # 0xF7FFFF: the low 19 bits are 0x7FFFF
    assert f.data[SIZE - 1] == 1 and f.data[0] == 2 and f.data[1] == 3
    assert _txn(f, [0x03, 0x07, 0xFF, 0xFF, 0, 0, 0])[4:] == b"\x01\x02\x03"


def test_fram_block_protection():
    f = Mb85rs4mt()
    _txn(f, [0x06])
    _txn(f, [0x01, 0x04])  # BP0: the upper quarter
    assert f.status == 0x04 and not f.wel
    _txn(f, [0x06])
    _txn(f, [0x02, 0x06, 0x00, 0x00, 9])
    _txn(f, [0x06])
    _txn(f, [0x02, 0x05, 0xFF, 0xFF, 9])
    assert f.data[0x60000] == 0 and f.data[0x5FFFF] == 9 and f.protected_writes == 1
    _txn(f, [0x01, 0x00])  # WRSR without WREN: ignored
    assert f.status & SR_BP


@given(st.integers(0, SIZE - 1), st.binary(min_size=1, max_size=64))
def test_fram_write_then_read(addr, data):
    f = Mb85rs4mt()
    _txn(f, [0x06])
    _txn(f, [0x02, addr >> 16, (addr >> 8) & 0xFF, addr & 0xFF, *data])
    out = _txn(f, [0x03, addr >> 16, (addr >> 8) & 0xFF, addr & 0xFF] + [0] * len(data))
    assert out[4:] == data
