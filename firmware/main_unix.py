# Entry point on the MicroPython unix port (the simulator runs this; see
# docs/ARCHITECTURE.md, "The unix board", for the options).
import sys
from ledlfw.board_unix import UnixBoard, FileMemory, PtyUart, FifoAdc, FailingFifoAdc, \
    Clock, PowerCut
from ledlfw.config import ConfigError
from ledlfw.logger import Logger, RATE_HZ, OVERSAMPLE
from ledlfw.panel import BUTTON_MARK

USAGE = "usage: main_unix.py --memory FILE --uart PATH --adc PATH [--baud N] [--speed X]" \
        " [--flight SECONDS]... [--start-time UNIX] [--logger-id N] [--gap-after N]" \
        " [--cut-after-bytes N] [--mark-tick N]... [--encoding plain|rice] [--battery-mv N]" \
        " [--axis CHANNEL=x|y|z]..."


def parse(argv):
    opts = {"baud": 9600, "speed": 1.0, "flight": [], "mark-tick": [], "start-time": None,
            "logger-id": 0x4C450001, "gap-after": -1, "cut-after-bytes": -1,
            "flight-gap": 60.0, "axis": []}
    i = 0
    while i < len(argv):
        key = argv[i]
        if not key.startswith("--") or i + 1 >= len(argv):
            raise ValueError(key)
        key, value = key[2:], argv[i + 1]
        if key == "flight":
            opts[key].append(float(value))
        elif key == "mark-tick":
            opts[key].append(int(value))
        elif key == "axis":
            opts[key].append(value)
        elif key in ("memory", "uart", "adc", "encoding"):
            opts[key] = value
        elif key in ("baud", "logger-id", "gap-after", "cut-after-bytes", "battery-mv"):
            opts[key] = int(value)
        elif key in ("speed", "start-time", "flight-gap"):
            opts[key] = float(value)
        else:
            raise ValueError(key)
        i += 2
    for key in ("memory", "uart", "adc"):
        if key not in opts:
            raise ValueError("--" + key)
    return opts


def set_axes(logger, specs):
    """--axis CHANNEL=AXIS: the channel's sensor is mounted on that body axis (the gyro
    and accelerometer mounts turn, seed III); written to the configuration, as
    SET_CONFIG would, only when it changes."""
    channels = [dict(c) for c in logger.config["channels"]]
    changed = False
    for spec in specs:
        name, _, axis = spec.partition("=")
        found = [c for c in channels if c["name"] == name]
        if not found:
            raise ValueError("--axis " + spec + ": no channel " + name)
        if found[0].get("axis") != axis:
            found[0]["axis"] = axis
            changed = True
    if changed:
        logger.set_config({"channels": channels})


def fast_forward(logger, board, seconds, first_tick, marks):
    """Record one flight of `seconds` in simulated time: time advances with the data.
    `marks`: sorted ADC tick numbers (counted since boot) at which the simulator presses
    the event-mark button, as the pilot would at each manoeuvre. Returns the next tick."""
    period = 1000000 // (RATE_HZ * OVERSAMPLE)
    logger.start()
    tick = logger.sampler.tick
    n = int(seconds * RATE_HZ * OVERSAMPLE)
    for i in range(n):
        board.clock.advance_us(period)
        tick()
        if marks and marks[0] <= first_tick + i:
            marks.pop(0)
            board.press(BUTTON_MARK)
            logger.buttons()
        if i % OVERSAMPLE == OVERSAMPLE - 1:
            logger.drain()
    logger.stop()
    return first_tick + n


def main(argv):
    try:
        opts = parse(argv)
    except ValueError as e:
        print("main_unix.py: bad option", e, file=sys.stderr)
        print(USAGE, file=sys.stderr)
        sys.exit(2)
    clock = Clock(opts["speed"])
    clock.simulated = True
    memory = FileMemory(opts["memory"], opts["cut-after-bytes"])
    uart = PtyUart(opts["uart"], clock, opts["baud"])
    if opts["gap-after"] >= 0:
        adc = FailingFifoAdc(opts["adc"], clock, opts["gap-after"])
    else:
        adc = FifoAdc(opts["adc"], clock)
    board = UnixBoard(memory, uart, adc, clock, opts["logger-id"])
    if "battery-mv" in opts:  # the unix board measures no battery unless told one
        board.battery_mv = lambda: opts["battery-mv"]
    try:
        logger = Logger(board)
        if "encoding" in opts and logger.config["encoding"] != opts["encoding"]:
            logger.set_config({"encoding": opts["encoding"]})  # as `ledl config` would
        try:
            set_axes(logger, opts["axis"])
        except (ValueError, ConfigError) as e:
            print("main_unix.py:", e, file=sys.stderr)
            sys.exit(2)
        if opts["start-time"] is not None:
            logger.set_clock(int(opts["start-time"] * 1000))
        marks = sorted(opts["mark-tick"])
        ticks = 0
        for seconds in opts["flight"]:
            ticks = fast_forward(logger, board, seconds, ticks, marks)
            clock.advance_us(int(opts["flight-gap"] * 1e6))
        clock.follow_real_time()
        print("ready")
        logger.run()
    except PowerCut:
        print("power cut", file=sys.stderr)
        sys.exit(99)


main(sys.argv[1:])
