# Helpers for the rp2 board tests: a wired board, time in steps, packets to the logger.
from rp2sim import world
import wiring
from ledlfw.board_rp2 import Rp2Board


def board(**kw):
    parts = wiring.wire(**kw)
    return Rp2Board(), parts


def run_ms(board, ms):
    """Let ms pass as the main loop's idle would: 1 ms steps, the board's update."""
    for _ in range(ms):
        board.update()
        world.advance_us(1000)


def record(logger, seconds):
    """A flight of `seconds` with the real timer callback: 5 ms steps, drain per frame."""
    logger.board.start_timer(200, logger.sampler.tick)
    logger.start()
    for i in range(int(seconds * 200)):
        world.advance_us(5000)
        if i % 10 == 9:
            logger.drain()
    return logger.stop()


def exchange(logger, port, data, ms=50):
    """Send bytes to the logger, run its main loop for `ms`, return what it sent."""
    port.inbox.extend(data)
    for _ in range(ms):
        logger.service()
        logger.board.idle(1)
    out = bytes(port.sent)
    port.sent = bytearray()
    return out
