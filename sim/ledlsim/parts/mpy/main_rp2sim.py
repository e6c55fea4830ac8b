# The simulated rp2 logger board: firmware/main.py, board_rp2.py and the logger, unchanged,
# on the simulated parts (rp2sim, machine and time stand-ins, FRAM and ADC models).
# Takes main_unix.py's options (docs/ARCHITECTURE.md, "The unix board"), so that
# ledlsim.server.SimLogger(firmware=<this file>) runs it in place of main_unix.py:
#
#   --memory FILE   the FRAM's contents, written through on every WRITE
#   --uart PATH     UART0's far end (a pty slave)
#   --adc PATH      ADC ticks (16 little-endian int16 counts per 200 Hz tick)
#   --baud N, --speed X, --flight SECONDS (repeatable), --start-time UNIX,
#   --logger-id N   (as a pending ledl-config.json when the memory is new: the way
#                   `ledl flash` configures a board), --flight-gap SECONDS
#   --ticks-to-wrap-ms N   start the tick counters N ms before they wrap (2**30)
#
# The board's file system is a folder `rp2fs` next to the memory file. Prints `ready`
# once it serves the UART.
import os
import sys
import json



def _dirname(path):
    return path.rsplit("/", 1)[0] if "/" in path else "."


_HERE = __file__ if __file__.startswith("/") else os.getcwd() + "/" + __file__
_PARTS = _dirname(_dirname(_HERE))  # sim/ledlsim/parts
_ROOT = _dirname(_dirname(_dirname(_PARTS)))
for p in (_PARTS, _ROOT + "/firmware"):
    if p not in sys.path:
        sys.path.append(p)

import select
from rp2sim import world
import wiring
from mb85rs4mt import SIZE

TICK_US = 5000


class PtyPort:
    def __init__(self, path):
        from ledlfw.board_unix import open_raw_tty
        self.f = open_raw_tty(path)
        self.poller = select.poll()
        self.poller.register(self.f, select.POLLIN)

    def write(self, data):
        try:
            return self.f.write(data) or 0
        except OSError:
            return 0  # the far end is gone for now: the bytes are lost, as on a wire

    def read_into(self, buf, n):
        if not self.poller.poll(0):
            return 0
        try:
            return self.f.readinto(buf) or 0
        except OSError:
            return 0


class FileBacking:
    """The FRAM model's bytes, kept in a file as the unix board keeps its memory."""

    def __init__(self, path):
        try:
            have = os.stat(path)[6]
        except OSError:
            have = -1
        self.new = have < 0
        if have < SIZE:
            with open(path, "ab") as f:
                f.write(bytes(SIZE - max(have, 0)))
        self.f = open(path, "r+b")
        self.data = bytearray(SIZE)
        self.f.readinto(self.data)
        self.mv = memoryview(self.data)

    def on_write(self, addr, n):
        while n > 0:
            k = min(n, SIZE - addr)
            self.f.seek(addr)
            self.f.write(self.mv[addr:addr + k])
            n -= k
            addr = 0


class AnalogFeed:
    """Moves world.analog on by one tick of the ADC stream whenever the converters were
    read since the last tick (only while the logger samples, as on the unix board).
    In simulated time it waits for the data; in real time a late tick keeps the last
    levels (an analog signal does not go away)."""

    def __init__(self, path, parts):
        self.f = open(path, "rb")
        self.poller = select.poll()
        self.poller.register(self.f, select.POLLIN)
        self.parts = parts
        self.seen = 0
        self.buf = bytearray(32)
        self.mv = memoryview(self.buf)
        self.late = 0

    def advance(self):
        n = self.parts.conversions()
        if n == self.seen:
            return
        self.seen = n
        got = 0
        while got < 32:
            if not world.realtime or got:
                self.poller.poll(-1)
            elif not self.poller.poll(0):
                self.late += 1
                return
            k = self.f.readinto(self.mv[got:])
            if not k:
                return
            got += k
        a = world.analog
        b = self.buf
        for i in range(16):
            v = b[2 * i] | (b[2 * i + 1] << 8)
            a[i] = 0 if v > 32767 else min(v, 4095)


def parse(argv):
    opts = {"baud": 9600, "speed": 1.0, "flight": [], "start-time": None,
            "logger-id": None, "flight-gap": 60.0, "ticks-to-wrap-ms": None}
    i = 0
    while i + 1 < len(argv):
        key, value = argv[i][2:], argv[i + 1]
        if key == "flight":
            opts[key].append(float(value))
        elif key in ("memory", "uart", "adc"):
            opts[key] = value
        elif key in ("baud", "logger-id", "ticks-to-wrap-ms"):
            opts[key] = int(value)
        elif key in ("speed", "start-time", "flight-gap"):
            opts[key] = float(value)
        else:
            raise ValueError(argv[i])
        i += 2
    return opts


def fast_forward(board, logger, seconds):
    from ledlfw.logger import RATE_HZ, OVERSAMPLE
    board.start_timer(RATE_HZ * OVERSAMPLE, logger.sampler.tick)
    logger.start()
    for i in range(int(seconds * RATE_HZ * OVERSAMPLE)):
        world.advance_us(TICK_US)
        if i % OVERSAMPLE == OVERSAMPLE - 1:
            logger.drain()
    logger.stop()


def main(argv):
    opts = parse(argv)
    backing = FileBacking(opts["memory"])
    from mb85rs4mt import Mb85rs4mt
    fram = Mb85rs4mt(backing.data, backing.on_write)
    parts = wiring.wire(PtyPort(opts["uart"]), fram)
    if opts["ticks-to-wrap-ms"] is not None:
        world.start_near_wrap(opts["ticks-to-wrap-ms"])
    fs = opts["memory"].rsplit("/", 1)[0] + "/rp2fs" if "/" in opts["memory"] else "rp2fs"
    try:
        os.mkdir(fs)
    except OSError:
        pass
    os.chdir(fs)
    if backing.new and opts["logger-id"] is not None:
        with open("ledl-config.json", "w") as f:
            json.dump({"logger_id": opts["logger-id"]}, f)
    feed = AnalogFeed(opts["adc"], parts)
    world.before_tick = feed.advance

    def before_run(board, logger):
        if opts["start-time"] is not None:
            logger.set_clock(int(opts["start-time"] * 1000))
        for seconds in opts["flight"]:
            fast_forward(board, logger, seconds)
            world.advance_us(int(opts["flight-gap"] * 1e6))
        world.follow_real_time(opts["speed"])
        print("ready")

    import main as firmware_main
    firmware_main.main(before_run)


main(sys.argv[1:])
