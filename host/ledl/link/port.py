"""Packets over a serial line (docs/PROTOCOL.md "Timing").

`Link` puts the framing of `framing.py` on a pyserial port opened only through
`serial.serial_for_url`, so a device path, a pty, socket://, rfc2217:// and spy://
all work unchanged. `Link.command` is the one function that frames, times out,
retries and turns ERROR replies into DeviceError; client.py builds on it.
"""
import random
import time

from .. import formats as f
from ..errors import BusyError, DeviceError, LinkError
from .framing import Packet, Receiver, encode_packet

POLL_S = 0.05  # longest a single port read blocks; every wait is bounded by a deadline
REOPEN_POLL_S = 0.2  # how often a vanished port is tried again (a USB adapter re-enumerates
# in 0.5-2 s)
SETTLE_S = 0.02  # after a baud change, before the first byte at the new speed (PROTOCOL.md
# SET_BAUD: the logger switches after its OK has left, ~10 ms at 9600)
REPLY_SLACK_S = 0.25  # PROTOCOL.md Timing: the logger answers within 100 ms of a command's
# last byte; the rest is the host's and the OS's scheduling (a USB adapter's 16 ms latency)
GAP_MIN_S = 0.1  # PROTOCOL.md Timing: the stream-gap silence is at least this ...
GAP_BYTES = 64  # ... or this many byte times (a logger refilling its 256-byte FIFO late)
REPLY_SIZE = 64  # reply bytes a command's timeout is budgeted for unless it says more
RETRIES = 2  # resends of an idempotent command before LinkError: one lost request and
# one lost reply on a line at 1e-4 (both rare) still get through
_DATA_TYPES = frozenset((f.Reply.PAGE_DATA, f.Reply.MEMORY_DATA))


class PortGone(LinkError):
    """Reading or writing the port failed: it vanished (an unplugged USB adapter) or
    broke. `Link.reopen` may bring it back."""


class Link:
    """One serial line to one logger.

    `url` (when opened with `Link.open`) lets `reopen` find the port again after it
    vanished, as a USB-serial adapter does when it is unplugged. `capacity_bytes()` is
    the line's capacity so far (baud/10 bytes a second, summed over baud changes).
    """

    def __init__(self, port, trace=None, url=None, first_seq=0):
        self.port = port
        self.port.timeout = POLL_S
        self.baud = port.baudrate or f.DEFAULT_BAUD
        self.trace = trace  # callable(direction "send"/"recv", Packet) or None
        self.url = url
        self.rx = Receiver(correct=_DATA_TYPES)
        self._seq = first_seq % 256
        self._last_rx = time.monotonic()
        self._t_baud = time.monotonic()  # since when the line runs at self.baud
        self._capacity = 0.0
        self.reopened = 0
        self.bytes_in = 0  # bytes received, garbage included
        self.packets_in = 0  # good packets received, of any kind
        self.echoes_in = 0  # of those, commands (what a loopback or an echoing modem sends)

    @classmethod
    def open(cls, url, baud=f.DEFAULT_BAUD, trace=None):
        # A random first seq: packets of a stream an earlier session left running
        # cannot pass for replies to this one.
        return cls(_open_port(url, baud), trace, url, random.randrange(256))

    def close(self):
        try:
            self.port.close()
        except Exception:  # a port that vanished may fail to close; it is gone anyway
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def capacity_bytes(self):
        """Bytes the line could have carried since it was opened (8N1)."""
        return self._capacity + (time.monotonic() - self._t_baud) * self.baud / 10

    def set_baud(self, baud):
        """Switch this end of the line to `baud` (the logger must switch too)."""
        self._capacity = self.capacity_bytes()
        self._t_baud = time.monotonic()
        try:
            self.port.baudrate = baud
        except Exception as exc:  # SerialException / ValueError / OSError
            raise LinkError(f"cannot set {baud} baud: {exc}") from None
        self.baud = baud
        self.rx = Receiver(correct=_DATA_TYPES)  # bytes at the old speed are garbage now

    def reopen(self, deadline):
        """Close the port and open `url` again until `deadline` (monotonic): the port
        vanished (USB adapter unplugged) or failed. True once it is open again."""
        if self.url is None:
            return False
        self.close()
        while True:
            try:
                port = _open_port(self.url, self.baud)
            except LinkError:
                if time.monotonic() + REOPEN_POLL_S > deadline:
                    return False
                time.sleep(REOPEN_POLL_S)  # the port is not back yet
                continue
            port.timeout = POLL_S
            port.reset_input_buffer()
            self.port = port
            self.rx = Receiver(correct=_DATA_TYPES)
            self.reopened += 1
            return True

    # --- timing (PROTOCOL.md "Timing") --------------------------------------------
    @property
    def byte_time(self):
        return 10.0 / self.baud

    def reply_timeout(self, request_len, reply_len):
        wire = request_len + reply_len + 2 * f.PACKET_OVERHEAD
        return wire * self.byte_time + REPLY_SLACK_S

    def gap_timeout(self, chunk=f.PAGE_SIZE):
        """Silence allowed between stream packets, or between bytes of one packet."""
        chunk = chunk or f.PAGE_SIZE
        packet = chunk + f.PAGE_DATA_OVERHEAD + f.PACKET_OVERHEAD
        return max(GAP_MIN_S, GAP_BYTES * self.byte_time) + packet * self.byte_time

    # --- packets -------------------------------------------------------------------
    def send(self, ptype, payload=b""):
        """Send one packet with a fresh seq; returns the seq."""
        self._seq = (self._seq + 1) % 256
        packet = Packet(ptype, self._seq, bytes(payload))
        try:
            self.port.write(encode_packet(ptype, self._seq, packet.payload))
            self.port.flush()
        except Exception as exc:  # pyserial raises SerialException or OSError
            raise PortGone(f"write failed: {exc}") from None
        if self.trace:
            self.trace("send", packet)
        return self._seq

    def _got(self, packet):
        self.packets_in += 1
        self.echoes_in += packet.type < 0x80  # command types: our own packets come back
        if self.trace:
            self.trace("recv", packet)
        return packet

    def heard(self):
        """What the line has brought so far, for a message about a silent logger."""
        if self.packets_in and self.echoes_in == self.packets_in:
            return "it only echoes what is sent (a loopback, a modem?)"
        if self.packets_in:
            return f"{self.packets_in} packet(s) received"
        if self.bytes_in:
            return f"{self.bytes_in} byte(s) received, none a ledl packet (another device," \
                   f" or another speed?)"
        return "nothing received"

    def receive(self, deadline, idle=None, chunk=f.PAGE_SIZE):
        """The next good packet, or None.

        None once time.monotonic() passes `deadline`, or, with `idle`, once the line
        has carried no byte at all for `idle` seconds (counted from this call at the
        earliest). Streams wait on silence, not on good packets: after a corrupted
        packet the next good one is two packet-times away, and when a new read
        replaces a stream the packet already on the wire must drain first.
        """
        silence = self.gap_timeout(chunk)
        called = time.monotonic()
        while True:
            packet = self.rx.next_packet()
            if packet is not None:
                return self._got(packet)
            now = time.monotonic()
            if self.rx.partial and now - self._last_rx > silence:
                self.rx.drop_first()  # a packet that never completes
                continue
            if now >= deadline:
                return None
            if idle is not None and now - max(self._last_rx, called) > idle:
                return self._flush()
            self._read(self.rx.missing())

    def _flush(self):
        """The line is silent: what is buffered will not grow; salvage any packet in it."""
        while self.rx.partial:
            self.rx.drop_first()
            packet = self.rx.next_packet()
            if packet is not None:
                return self._got(packet)
        return None

    def _read(self, wanted):
        try:
            data = self.port.read(max(wanted, self.port.in_waiting))
        except Exception as exc:  # SerialException / OSError (e.g. EIO on a closed pty)
            raise PortGone(f"read failed: {exc}") from None
        if data:
            self._last_rx = time.monotonic()
            self.bytes_in += len(data)
            self.rx.feed(data)

    def command(self, ptype, payload=b"", expect=(f.Reply.OK,), reply_size=REPLY_SIZE,
                retries=RETRIES):
        """Send a command and return its reply packet.

        payload: bytes, or a callable building them per attempt (e.g. SET_CLOCK).
        expect: reply types accepted. Replies to other seqs (stale stream packets) are
        skipped. ERROR raises DeviceError; silence after `retries` resends, LinkError.
        """
        for _attempt in range(retries + 1):
            body = payload() if callable(payload) else payload
            seq = self.send(ptype, body)
            deadline = time.monotonic() + self.reply_timeout(len(body), reply_size)
            while (packet := self.receive(deadline)) is not None:
                if packet.seq != seq:
                    continue
                if packet.type == f.Reply.ERROR:
                    raise device_error(packet, ptype)
                if packet.type in expect:
                    return packet
        where = f" on {self.url}" if self.url else ""
        raise LinkError(f"{f.type_name(ptype)}: no reply{where} after {retries + 1} "
                        f"attempt(s) at {self.baud} baud ({self.heard()})")


def _open_port(url, baud):
    import serial

    try:
        # exclusive: a second ledl on the same port is refused instead of sharing bytes
        return serial.serial_for_url(url, baudrate=baud, timeout=POLL_S, exclusive=True)
    except (serial.SerialException, ValueError, OSError) as exc:
        if "exclusively lock" in str(exc):
            raise PortBusy(f"{url} is in use{holders(url)}: one program at a time on a "
                           f"logger's port") from None
        # pyserial wraps the OS error ("could not open port X: [Errno 2] ..."): say it once
        cause = getattr(exc.__context__, "strerror", None) or \
            getattr(exc, "strerror", None) or str(exc)
        raise LinkError(f"cannot open {url}: {cause}") from None


class PortBusy(BusyError, LinkError):
    """Another program holds the port."""


def holders(path):
    """' by PID (command)' for processes that have `path` open (Linux /proc), or ''."""
    import os

    try:
        target = os.path.realpath(path)
        found = []
        for pid in filter(str.isdigit, os.listdir("/proc")):
            if int(pid) == os.getpid():
                continue
            try:
                fds = os.listdir(f"/proc/{pid}/fd")
                if any(os.path.realpath(f"/proc/{pid}/fd/{fd}") == target for fd in fds):
                    with open(f"/proc/{pid}/cmdline", "rb") as fh:
                        cmd = fh.read().replace(b"\0", b" ").decode(errors="replace").strip()
                    found.append(f"{pid} ({cmd[:80]})")
            except OSError:
                continue
        return f" by process {', '.join(found)}" if found else ""
    except OSError:
        return ""


def device_error(packet, ptype):
    try:
        err = f.Error.parse(packet.payload)
    except Exception:  # a malformed ERROR is still a refusal
        return DeviceError(-1, packet.payload.hex(), ptype)
    return DeviceError(err.code, err.message, ptype)


class TraceLog:
    """A trace callable writing one line per packet to a text file object."""

    def __init__(self, stream, show_bytes=16):
        self.stream = stream
        self.show_bytes = show_bytes
        self.t0 = time.monotonic()

    def __call__(self, direction, packet):
        arrow = "->" if direction == "send" else "<-"
        head = packet.payload[: self.show_bytes].hex(" ")
        more = " …" if len(packet.payload) > self.show_bytes else ""
        self.stream.write(f"{time.monotonic() - self.t0:9.3f} {arrow} {packet} {head}{more}\n")
