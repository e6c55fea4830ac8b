"""Pseudo-terminals for the simulator: a raw pty pair, a tty's termios speed, and the
bytes waiting in a pty (what the line needs to follow each end's speed)."""

import fcntl
import os
import struct
import termios
import tty

SPEEDS = {getattr(termios, f"B{b}"): b for b in
          (1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)
          if hasattr(termios, f"B{b}")}  # termios speed code -> baud


def open_pty():
    """Create a raw pty pair: `(master_fd, slave_fd, slave_path)`.

    The slave is opened with O_NOCTTY so that no process gets it as its controlling
    terminal (and a SIGHUP when the other end closes); the master is non-blocking.
    """
    master, slave = os.openpty()
    path = os.ttyname(slave)
    os.close(slave)
    slave = os.open(path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(master)
    tty.setraw(slave)
    os.set_blocking(master, False)
    return master, slave, path


def set_speed(fd, baud):
    """Set a tty's termios speed (what a serial port's owner does; the line reads it)."""
    code = getattr(termios, f"B{baud}", None)
    if code is None:
        return
    attrs = termios.tcgetattr(fd)
    attrs[4] = attrs[5] = code
    termios.tcsetattr(fd, termios.TCSANOW, attrs)


def backlog(fd):
    """Bytes waiting to be read from a pty master (what its slave has written)."""
    if fd is None:
        return 0
    try:
        return struct.unpack("i", fcntl.ioctl(fd, termios.FIONREAD, b"\0" * 4))[0]
    except OSError:
        return 0
