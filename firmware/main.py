# Entry point on the logger board (Raspberry Pi Pico): runs at power-on.
#
# Builds the rp2 board, applies a configuration left by `ledl flash` (CONFIG_FILE: the
# same JSON object of changes as the SET_CONFIG command takes; it is renamed once
# applied), and runs the logger. A missing or wrong part (BoardFault) or a crash shows
# the fault pattern on the LED; a crash restarts the board after FAULT_RESET_MS, so
# a glitch in flight costs seconds of data, not the rest of the flight.
import sys
import time
import json
import os
from ledlfw.board_rp2 import Rp2Board, BoardFault, LED_FAULT
from ledlfw.logger import Logger
from ledlfw.ring import RING_PAGES

CONFIG_FILE = "ledl-config.json"
FAULT_RESET_MS = 10000


def apply_config(logger, path=CONFIG_FILE):
    """Apply and rename a pending configuration file; True if one was applied."""
    try:
        with open(path) as f:
            changes = json.load(f)
    except OSError:
        return False  # none pending
    except ValueError as e:
        print("ledl: %s is not JSON (%s); not applied" % (path, e))
        os.rename(path, path + ".rejected")
        return False
    try:
        logger.set_config(changes)
    except Exception as e:
        print("ledl: %s rejected: %s" % (path, e))
        os.rename(path, path + ".rejected")
        return False
    os.rename(path, path + ".applied")
    print("ledl: configuration applied from", path)
    return True


def nearly_full(logger):
    return lambda: RING_PAGES - logger.ring.used() < RING_PAGES // 10


def fault_blink(led, ms):
    """Blink the fault pattern for ms (forever if ms < 0); Ctrl-C reaches the REPL."""
    t0 = time.ticks_ms()
    while ms < 0 or time.ticks_diff(time.ticks_ms(), t0) < ms:
        led.toggle()
        time.sleep_ms(100)


def main(before_run=None):
    """Boot and run the logger. `before_run(board, logger)`, if given, runs just before
    the main loop (the simulator records its fast-forward flights there)."""
    try:
        board = Rp2Board()
    except BoardFault as e:
        print("ledl: board fault:", e)
        from machine import Pin
        fault_blink(Pin(25, Pin.OUT), -1)
        return
    print("ledl: battery %d mV" % board.battery_mv())
    try:
        logger = Logger(board)
        apply_config(logger)
        board.fill = nearly_full(logger)
        if before_run is not None:
            before_run(board, logger)
        logger.run()
    except KeyboardInterrupt:  # mpremote and the REPL stop the logger this way
        board.stop_timer()
        raise
    except Exception as e:
        board.stop_timer()
        sys.print_exception(e)
        board.led(LED_FAULT)
        t0 = time.ticks_ms()
        while time.ticks_diff(time.ticks_ms(), t0) < FAULT_RESET_MS:
            board.update()
            time.sleep_ms(10)
        import machine
        machine.reset()


if __name__ == "__main__":
    main()
