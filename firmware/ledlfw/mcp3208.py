# Two Microchip MCP3208 (8-channel 12-bit SPI ADCs): the logger's 16 inputs on the rp2
# board. The driver takes its bus and chip-select pins from the board; `read` runs in
# the 200 Hz hard-timer callback, so it only indexes preallocated buffers.
from micropython import const

_MCP_START_SGL = const(0x06)
_MCP_NULL_BIT = const(0x10)


class Mcp3208Pair:
    """Two MCP3208 (inputs 0-7 on the first, 8-15 on the second). One conversion is a
    3-byte exchange: send [0x06 | ch >> 2, (ch & 3) << 6, 0], result
    ((rx[1] & 0x0F) << 8) | rx[2]. `read` runs in the timer interrupt."""

    def __init__(self, bus, cs0, cs1):
        self.bus = bus  # .spi: the board's shared bus (the timer owns it when it runs)
        self.cs = (cs0, cs1)  # chip selects of the two converters, output Pins, high
        self.rx = bytearray(3)
        self.buf = bytearray(32)  # one uint16 word per ADC input, as the sampler reads
        self.tx = []
        self.chip = []
        self.n = 0
        self.configure(range(16))

    def configure(self, inputs):
        # one preallocated 3-byte command per channel: the callback only indexes these
        tx, chip, words = [], [], []
        for i in inputs:
            words.append(2 * (i & 15))
            ch = i & 7
            tx.append(bytearray((_MCP_START_SGL | (ch >> 2), (ch & 3) << 6, 0)))
            chip.append(self.cs[(i >> 3) & 1])
        self.tx, self.chip, self.words, self.n = tx, chip, words, len(tx)

    def read(self):
        """Convert every configured input into its word of `buf` and return 0 (the
        words' offset), or -1 if a converter did not answer (the sampler records a gap)."""
        spi = self.bus.spi
        rx = self.rx
        tx = self.tx
        chip = self.chip
        words = self.words
        buf = self.buf
        ok = 0
        for i in range(self.n):
            cs = chip[i]
            cs(0)
            spi.write_readinto(tx[i], rx)
            cs(1)
            if rx[1] & _MCP_NULL_BIT:
                ok = -1
            w = words[i]
            buf[w] = rx[2]
            buf[w + 1] = rx[1] & 0x0F
        return ok
