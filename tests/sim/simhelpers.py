"""Helpers for the simulator tests: ptys, a line between them, bounded waits."""

import os
import select
import time

from ledlsim.line import Line, open_pty


def wait_for(predicate, timeout=10.0, interval=0.01):
    """Wait until predicate() is true; fail the test after `timeout` seconds."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"condition not met within {timeout} s")
        time.sleep(interval)


def read_exactly(fd, n, timeout=10.0, stamps=None):
    """Read n bytes from fd (bounded); with `stamps`, append (monotonic, count) per read."""
    out = bytearray()
    deadline = time.monotonic() + timeout
    poller = select.poll()
    poller.register(fd, select.POLLIN)
    while len(out) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise AssertionError(f"read {len(out)} of {n} bytes within {timeout} s")
        if poller.poll(left * 1000):
            chunk = os.read(fd, n - len(out))
            out += chunk
            if stamps is not None:
                stamps.append((time.monotonic(), len(out)))
    return bytes(out)


class Ptys:
    """Two raw ptys; the test holds the slaves (host end and logger end)."""

    def __init__(self):
        self.host_master, self.host_slave, self.host_path = open_pty()
        self.logger_master, self.logger_slave, self.logger_path = open_pty()

    def line(self, **kw):
        return Line(self.host_master, self.logger_master, **kw)

    def close(self):
        for fd in (self.host_master, self.host_slave, self.logger_master, self.logger_slave):
            os.close(fd)

