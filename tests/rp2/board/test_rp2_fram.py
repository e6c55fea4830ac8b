# The MB85RS4MT driver against the byte-level FRAM model.
from mpytest import run, raises
from rp2sim import world
import wiring
from mb85rs4mt import Mb85rs4mt, SR_BP
from ledlfw.board_rp2 import Rp2Board, BoardFault
from rp2harness import board, record
from ledlfw.logger import Logger


def test_boot_reads_the_id_and_leaves_write_disabled():
    b, parts = board()
    assert parts.fram.transactions >= 4  # RDID, RDSR, WREN, RDSR, WRDI, RDSR
    assert not parts.fram.wel and b.memory.status() == 0


def test_a_missing_fram_is_a_clear_fault():
    wiring.wire(with_fram=False)
    e = raises(BoardFault, Rp2Board)
    assert "no FRAM answers" in str(e) and "ffffffff" in str(e), e


class OtherChip(Mb85rs4mt):
    def _data(self, byte):
        if self.opcode == 0x9F:
            self.index += 1
            return (0x04, 0x7F, 0x48, 0x03)[self.index - 1] if self.index <= 4 else 0
        return Mb85rs4mt._data(self, byte)


def test_a_different_chip_is_a_clear_fault():
    wiring.wire(fram=OtherChip())
    e = raises(BoardFault, Rp2Board)
    assert "not an MB85RS4MT" in str(e) and "047f4803" in str(e), e


def test_block_protection_left_on_is_cleared_at_boot():
    fram = Mb85rs4mt()
    fram.status = SR_BP
    b, parts = board(fram=fram)
    assert fram.status == 0
    b.memory.write(0x7FF00, b"top")
    assert fram.data[0x7FF00:0x7FF03] == b"top" and fram.protected_writes == 0


def test_write_and_read_with_three_byte_addresses():
    b, parts = board()
    for addr in (0, 1, 0xFF, 0x100, 0x10000, 0x12345, 0x7FFF0):
        data = bytes((addr + i * 7) & 0xFF for i in range(16))
        b.memory.write(addr, data)
        assert parts.fram.data[addr:addr + 16] == data, hex(addr)
        buf = bytearray(16)
        b.memory.read(addr, buf)
        assert buf == data, hex(addr)
    assert parts.fram.ignored_writes == 0


def test_every_write_is_write_enabled_and_the_latch_clears():
    b, parts = board()
    for i in range(50):
        b.memory.write(i * 100, b"x" * (i + 1))
        assert not parts.fram.wel
    assert parts.fram.ignored_writes == 0


def test_the_model_ignores_a_write_without_wren():
    b, parts = board()
    fram = parts.fram
    cs = b.memory.cs
    spi = b.bus.spi
    cs(0)
    spi.write(bytes((0x02, 0, 0, 5, 0xAA)))
    cs(1)
    assert fram.data[5] == 0 and fram.ignored_writes == 1


def test_addresses_outside_the_memory_are_refused():
    b, parts = board()
    raises(ValueError, b.memory.write, 524288, b"x")
    raises(ValueError, b.memory.read, -1, bytearray(1))


def test_the_bus_is_back_at_the_adc_rate_after_each_fram_transaction():
    b, parts = board()
    b.memory.read(0, bytearray(2048))
    assert b.bus.spi.baudrate == 1000000 and not b.bus.busy


def test_a_recorded_flight_lands_in_the_fram_as_the_ring_says():
    b, parts = board()
    lg = Logger(b)
    flight, frames = record(lg, 10)
    assert 200 <= frames <= 201 and parts.fram.ignored_writes == 0
    lg2 = Logger(b)  # a second boot reads the same memory back
    assert [f[0] for f in lg2.ring.flights()] == [flight]
    assert world.irq_error is None


run(globals())
