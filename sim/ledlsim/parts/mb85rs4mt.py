# Fujitsu MB85RS4MT (512 K x 8 SPI FRAM), modelled byte by byte.
#
# Datasheet DS501-00045: opcodes WREN 06, WRDI 04, RDSR 05, WRSR 01, READ 03, FSTRD 0B,
# WRITE 02, RDID 9F, SLEEP B9. What the model enforces:
# - write enable: WRITE and WRSR do nothing unless WEL is set; WEL is set by WREN and
#   cleared when CS rises after WRDI, WRITE or WRSR (so: WREN before every write);
#   ignored writes are counted in `ignored_writes`;
# - 3-byte addresses, of which the low 19 bits count; READ and WRITE run on through the
#   memory and wrap from 0x7FFFF to 0;
# - the status register: WPEN (bit 7), BP1/BP0 (bits 3, 2: block protection of the
#   upper quarter, half or all), WEL (bit 1); protected bytes are not written
#   (`protected_writes`); the WP pin is tied high on the board;
# - RDID answers 04 7F 49 03; SLEEP: the chip ignores the transaction that wakes it;
# - unknown opcodes are ignored (`unknown_opcodes`). DOUT reads 0xFF (pull-up) when
#   the chip does not drive it.
SIZE = 524288
_MASK = SIZE - 1
ID = b"\x04\x7f\x49\x03"

WREN = 0x06
WRDI = 0x04
RDSR = 0x05
WRSR = 0x01
READ = 0x03
FSTRD = 0x0B
WRITE = 0x02
RDID = 0x9F
SLEEP = 0xB9
SR_WPEN = 0x80
SR_BP = 0x0C
SR_WEL = 0x02

_OPCODE = 0
_ADDRESS = 1
_DUMMY = 2
_DATA = 3
_IGNORE = 4


class Mb85rs4mt:
    max_hz = 40000000
    modes = ((0, 0), (1, 1))

    def __init__(self, data=None, on_write=None):
        self.data = data if data is not None else bytearray(SIZE)
        self.on_write = on_write  # (addr, n) after each WRITE, for a backing file
        self.status = 0  # nonvolatile bits only; WEL below
        self.wel = False
        self.sleeping = False
        self.state = _IGNORE
        self.opcode = 0
        self.addr = 0
        self.need = 0
        self.index = 0
        self.dirty_start = -1
        self.dirty_n = 0
        self.selected = False
        # what the tests look at
        self.transactions = 0
        self.bytes_read = 0
        self.bytes_written = 0
        self.ignored_writes = 0
        self.protected_writes = 0
        self.unknown_opcodes = 0

    def select(self):
        self.selected = True
        self.transactions += 1
        if self.sleeping:  # CS falling wakes the chip; this transaction is lost
            self.sleeping = False
            self.state = _IGNORE
            self.opcode = 0
            return
        self.state = _OPCODE
        self.opcode = 0

    def deselect(self):
        self.selected = False
        op = self.opcode
        if op == WREN:
            self.wel = True
        elif op in (WRDI, WRITE, WRSR):
            self.wel = False
        elif op == SLEEP:
            self.sleeping = True
        if self.dirty_start >= 0:
            if self.on_write is not None:
                self.on_write(self.dirty_start, self.dirty_n)
            self.dirty_start = -1
            self.dirty_n = 0
        self.opcode = 0
        self.state = _IGNORE

    def status_register(self):
        return self.status | (SR_WEL if self.wel else 0)

    def protected(self, addr):
        bp = (self.status & SR_BP) >> 2
        if bp == 0:
            return False
        return addr >= SIZE - (SIZE >> (3 - bp)) if bp < 3 else True

    def exchange(self, byte):
        state = self.state
        if state == _OPCODE:
            return self._opcode(byte)
        if state == _ADDRESS:
            self.addr = ((self.addr << 8) | byte) & 0xFFFFFF
            self.need -= 1
            if self.need == 0:
                self.addr &= _MASK
                self.state = _DUMMY if self.opcode == FSTRD else _DATA
                if self.opcode == WRITE and not self.wel:
                    self.ignored_writes += 1
                    self.state = _IGNORE
            return 0xFF
        if state == _DUMMY:
            self.state = _DATA
            return 0xFF
        if state == _DATA:
            return self._data(byte)
        return 0xFF

    def _opcode(self, op):
        self.opcode = op
        self.state = _IGNORE
        if op in (READ, FSTRD, WRITE):
            self.state = _ADDRESS
            self.addr = 0
            self.need = 3
        elif op in (RDSR, RDID, WRSR):
            self.state = _DATA
            self.index = 0
            if op == WRSR and not self.wel:
                self.ignored_writes += 1
                self.state = _IGNORE
        elif op not in (WREN, WRDI, SLEEP):
            self.unknown_opcodes += 1
            self.opcode = 0
        return 0xFF

    def _data(self, byte):
        op = self.opcode
        if op == READ or op == FSTRD:
            out = self.data[self.addr]
            self.addr = (self.addr + 1) & _MASK
            self.bytes_read += 1
            return out
        if op == WRITE:
            a = self.addr
            if self.protected(a):
                self.protected_writes += 1
            else:
                self.data[a] = byte
                self.bytes_written += 1
            if self.dirty_start < 0:
                self.dirty_start = a
            self.dirty_n += 1  # the span since the first byte (it may wrap)
            self.addr = (a + 1) & _MASK
            return 0xFF
        if op == RDSR:
            return self.status_register()
        if op == RDID:
            i = self.index
            self.index = i + 1
            return ID[i] if i < 4 else 0xFF
        if op == WRSR:
            if self.index == 0:
                self.status = byte & (SR_WPEN | SR_BP)
            self.index += 1
            return 0xFF
        return 0xFF
