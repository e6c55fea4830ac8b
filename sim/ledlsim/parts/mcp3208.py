# Microchip MCP3208 (8-channel 12-bit SAR ADC, SPI), modelled clock by clock.
#
# Datasheet DS21298, section 6: with CS low, the first 1 on DIN is the start bit, then
# SGL/DIFF, D2, D1, D0. DOUT is high-impedance until the clock after D0 (sampling),
# then a null bit (0), the 12-bit result MSB first, then - if the clocks go on - the
# result again LSB first (B1..B11, B0 is shared), then zeros. Modes 0,0 and 1,1.
#
# `exchange(byte)` clocks eight bits in and returns the eight bits the master reads.
# A high-impedance DOUT reads as 1 (MISO has a pull-up on the board), so a driver that
# forgets to mask the bits before the null bit gets wrong counts here, as on the board.
# Runs under MicroPython in interrupt context: allocates nothing.

_Z = 1  # what the master reads from a high-impedance DOUT (pull-up)
_WAIT_START = 0
_COMMAND = 1
_OUTPUT = 2


class Mcp3208:
    max_hz = 1350000  # fCLK limit at 3.3 V, interpolated between 2.7 V and 5 V
    modes = ((0, 0), (1, 1))

    def __init__(self, inputs, base=0):
        self.inputs = inputs  # analog levels as counts 0..4095; this chip sees base..base+7
        self.base = base
        self.state = _WAIT_START
        self.bits = 0
        self.command = 0
        self.phase = 0
        self.value = 0
        self.conversions = 0
        self.last_channel = -1
        self.selected = False

    def select(self):
        self.selected = True
        self.state = _WAIT_START
        self.bits = 0
        self.command = 0
        self.phase = 0

    def deselect(self):
        self.selected = False

    def _convert(self, command):
        ch = command & 7
        if command & 8:  # single-ended
            v = self.inputs[self.base + ch]
        else:  # differential pair, IN+ first
            pair = self.base + (ch & 6)
            plus = pair + (ch & 1)
            minus = pair + 1 - (ch & 1)
            v = self.inputs[plus] - self.inputs[minus]
        if v < 0:
            v = 0
        elif v > 4095:
            v = 4095
        self.conversions += 1
        self.last_channel = ch
        return v

    def clock(self, din):
        """One SCK cycle: DIN in, returns DOUT as the master samples it."""
        state = self.state
        if state == _WAIT_START:
            if din:
                self.state = _COMMAND
                self.bits = 0
                self.command = 0
            return _Z
        if state == _COMMAND:
            self.command = (self.command << 1) | din
            self.bits += 1
            if self.bits == 4:
                self.state = _OUTPUT
                self.phase = 0
                self.value = self._convert(self.command)
            return _Z
        p = self.phase + 1
        self.phase = p
        if p == 1:
            return _Z  # still sampling
        if p == 2:
            return 0  # null bit
        if p <= 14:
            return (self.value >> (14 - p)) & 1  # B11 .. B0
        if p <= 25:
            return (self.value >> (p - 14)) & 1  # B1 .. B11, LSB first
        return 0

    def exchange(self, byte):
        out = 0
        for bit in range(7, -1, -1):
            out |= self.clock((byte >> bit) & 1) << bit
        return out
