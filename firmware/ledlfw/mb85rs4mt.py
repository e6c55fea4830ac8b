# Fujitsu MB85RS4MT, 512 K x 8 SPI FRAM: the logger's memory on the rp2 board.
# Opcodes WREN 06, WRDI 04, RDSR 05, WRSR 01, READ 03 / WRITE 02 + 3 address bytes,
# RDID 9F -> 04 7F 49 03. The driver takes its bus and chip-select pin from the board.
import binascii
from micropython import const

_WREN = const(0x06)
_WRDI = const(0x04)
_RDSR = const(0x05)
_WRSR = const(0x01)
_READ = const(0x03)
_WRITE = const(0x02)
_RDID = const(0x9F)
_SR_WEL = const(0x02)
_SR_BP = const(0x0C)
FRAM_ID = b"\x04\x7f\x49\x03"  # Fujitsu, continuation code, 4 Mbit, MB85RS4MT
MEMORY_SIZE = const(524288)

# MCP3208: start bit and single-ended mode in the first byte; the null bit in reply
# byte 1 is low whenever a converter answered (MISO has a pull-up: an absent chip
# reads all ones).


class BoardFault(Exception):
    """The board cannot run: a part is missing or not the one expected."""


class Fram:
    """MB85RS4MT, 512 K x 8 FRAM: WREN before every write (the chip clears its write
    enable latch after each WRITE), READ/WRITE with 3-byte addresses, no write wait."""

    def __init__(self, bus, cs, where="SPI0"):
        self.bus = bus  # .spi, .acquire(), .release(): the board's shared bus
        self.cs = cs  # chip select, an output Pin, high
        self.where = where  # for the fault message, e.g. "SPI0 CS GP17"
        self.size = MEMORY_SIZE
        self._cmd = bytearray(4)
        self._one = bytearray(1)
        self._reply = bytearray(4)

    def check(self):
        """Raise BoardFault unless an MB85RS4MT answers and takes write enables; clear
        any block protection (writes there would be ignored without a word)."""
        ident = self._reply
        self._command(_RDID, ident)
        if ident != FRAM_ID:
            what = "no FRAM answers" if ident in (b"\xff" * 4, b"\x00" * 4) \
                else "not an MB85RS4MT"
            raise BoardFault("%s on %s: RDID %s, expected %s" % (
                what, self.where, binascii.hexlify(bytes(ident)).decode(),
                binascii.hexlify(FRAM_ID).decode()))
        if self.status() & _SR_BP:
            self._simple(_WREN)
            self._command(_WRSR, bytearray(1))  # status 0: no protection
        self._simple(_WREN)
        wel = self.status() & _SR_WEL
        self._simple(_WRDI)
        if not wel or self.status() & (_SR_WEL | _SR_BP):
            raise BoardFault("FRAM ignores WREN/WRSR (status %02x)" % self.status())

    def _simple(self, opcode):
        self.bus.acquire()
        try:
            self._one[0] = opcode
            self.cs(0)
            self.bus.spi.write(self._one)
            self.cs(1)
        finally:
            self.bus.release()

    def _command(self, opcode, reply):
        """opcode, then: read into `reply` (RDID, RDSR) or, for WRSR, send it."""
        self.bus.acquire()
        try:
            self._one[0] = opcode
            self.cs(0)
            self.bus.spi.write(self._one)
            if opcode == _WRSR:
                self.bus.spi.write(reply)
            else:
                self.bus.spi.readinto(reply)
            self.cs(1)
        finally:
            self.bus.release()

    def _address(self, opcode, addr):
        if addr < 0 or addr >= MEMORY_SIZE:
            raise ValueError("FRAM address")
        c = self._cmd
        c[0] = opcode
        c[1] = addr >> 16
        c[2] = (addr >> 8) & 0xFF
        c[3] = addr & 0xFF
        return c

    def read(self, addr, buf):
        cmd = self._address(_READ, addr)
        self.bus.acquire()
        try:
            self.cs(0)
            self.bus.spi.write(cmd)
            self.bus.spi.readinto(buf)
            self.cs(1)
        finally:
            self.bus.release()

    def write(self, addr, data):
        cmd = self._address(_WRITE, addr)
        self.bus.acquire()
        try:
            spi = self.bus.spi
            self._one[0] = _WREN
            self.cs(0)
            spi.write(self._one)
            self.cs(1)
            self.cs(0)
            spi.write(cmd)
            spi.write(data)
            self.cs(1)
        finally:
            self.bus.release()

    def status(self):
        self._command(_RDSR, self._one)
        return self._one[0]
