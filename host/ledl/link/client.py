"""One short method per logger command (docs/PROTOCOL.md "Commands and replies").

Every command goes through `Link.command`; replies come back parsed with the
structures of formats.py (construct Containers: attribute access, e.g. `.logger_id`).
"""
import json
import struct
import time
import typing

from .. import formats as f
from ..errors import DeviceError, FormatError, LinkError
from .port import REPLY_SIZE, RETRIES, Link, device_error

R = f.Reply
CONFIG_REPLY_SIZE = f.MAX_PAYLOAD  # GET/SET_CONFIG: the 16-channel JSON is 1438 bytes
# (~1.5 s at 9600), more with longer names: the reply timeout is budgeted for a full packet
ABORT_AGAIN_S = 2.0  # an ABORT unanswered while a stale stream flows is sent again
# after this (it may have been lost), then at doubling intervals ...
ABORT_AGAIN_MAX_S = 16.0  # ... up to this; each costs 10 bytes and an OK of 10 bytes
FLIGHTS_REPLY_SIZE = 2 + 20 * f.FLIGHTS_PER_REPLY  # PROTOCOL.md 0x83: count, 20-byte entries
STREAM_OVERRUN = 2  # a stream generator gives up after twice its wire time ...
STREAM_SLACK_S = 5.0  # ... plus this (a stream far past its length has gone wrong)
STALE_STREAM_BYTES = 2 * f.MEMORY_SIZE  # more stale stream than any read can carry
# (the whole memory, framing included) means something other than a logger streaming


class Stopped(typing.NamedTuple):
    flight: int
    frames: int


class Marked(typing.NamedTuple):
    frame: int
    mark: int


def _parse(struct, packet):
    try:
        return struct.parse(packet.payload)
    except Exception as exc:  # construct raises many kinds; all mean "not the format"
        raise FormatError(f"malformed {packet.name} reply: {exc}") from None


def _json(packet):
    try:
        return json.loads(packet.payload.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FormatError(f"{packet.name} reply is not JSON: {exc}") from None


def _overhead(nbytes, chunk):
    """Framing bytes around `nbytes` of data sent in chunks of `chunk` (0: a page)."""
    chunk = min(chunk or f.PAGE_SIZE, f.PAGE_SIZE)
    packets = -(-nbytes // chunk)
    return packets * (f.PACKET_OVERHEAD + f.PAGE_DATA_OVERHEAD)


STREAM_DATA = {R.PAGE_DATA: f.PageData, R.NO_PAGE: f.NoPage, R.MEMORY_DATA: f.MemoryData,
               R.READ_DONE: f.ReadDone}


def parse_stream_packet(packet):
    """The parsed payload of a stream packet (PAGE_DATA, NO_PAGE, MEMORY_DATA, READ_DONE)."""
    return _parse(STREAM_DATA[packet.type], packet)


class Client:
    """Talks to one logger over a Link. Use `Client.open(url, baud)` or wrap a Link."""

    def __init__(self, link):
        self.link = link

    @classmethod
    def open(cls, url, baud=f.DEFAULT_BAUD, trace=None):
        return cls(Link.open(url, baud, trace))

    def close(self):
        self.link.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, cmd, payload=b"", expect=R.OK, reply_size=REPLY_SIZE, retries=RETRIES):
        expect = expect if isinstance(expect, tuple) else (expect,)
        return self.link.command(cmd, payload, expect, reply_size, retries)

    # --- queries (idempotent: retried) -----------------------------------------------
    def identify(self):
        """The logger's identity, checked against the geometry this host reads."""
        return check_identity(_parse(f.Identity, self._call(f.Cmd.IDENTIFY, expect=R.IDENTITY)))

    def status(self):
        return _parse(f.Status, self._call(f.Cmd.STATUS, expect=R.STATUS))

    def list_flights(self):
        """Flight entries (oldest first): .flight, .flags.header/.ended/.recording, ...

        A reply holds at most f.FLIGHTS_PER_REPLY entries; more are fetched by start index."""
        out = []
        while True:
            arg = struct.pack("<H", len(out)) if out else b""
            page = _parse(f.Flights, self._call(f.Cmd.LIST_FLIGHTS, arg, expect=R.FLIGHTS,
                                                reply_size=FLIGHTS_REPLY_SIZE))
            out.extend(page)
            if len(page) < f.FLIGHTS_PER_REPLY:
                return out

    def get_config(self):
        return _json(self._call(f.Cmd.GET_CONFIG, expect=R.CONFIG,
                                reply_size=CONFIG_REPLY_SIZE))

    def set_config(self, changes):
        """Merge `changes` (dict) into the configuration; returns the new configuration."""
        body = json.dumps(changes, separators=(",", ":")).encode()
        return _json(self._call(f.Cmd.SET_CONFIG, body, expect=R.CONFIG,
                                reply_size=CONFIG_REPLY_SIZE))

    def ping(self, data=b"ledl", retries=RETRIES):
        reply = self._call(f.Cmd.PING, bytes(data), expect=R.PONG, reply_size=len(data),
                           retries=retries)
        if reply.payload != bytes(data):
            raise LinkError("PING answered with different bytes")
        return reply.payload

    def abort(self):
        self._call(f.Cmd.ABORT)

    def end_stream(self, keep=None):
        """End a READ stream an earlier session left running (a host killed mid-stream:
        the logger would go on streaming for minutes, each reply waiting behind a
        stream packet). ABORT is answered after the packet on the wire; a silent line
        ends the wait sooner. True when answered.

        Behind a deep buffer (a serial server, a radio link) the answer comes only after
        what the buffer holds of the old stream, a minute or more: the wait goes on as
        long as the logger's packets keep coming (each proves it is there), the ABORT
        is sent again now and then in case it was lost, and `keep(packet)` gets every
        stream packet on the way, verified data the caller may use."""
        link = self.link
        asked = {link.send(f.Cmd.ABORT)}
        wait = link.reply_timeout(0, 0) + link.gap_timeout(f.PAGE_SIZE)  # one packet
        idle = link.reply_timeout(0, 16)
        now = time.monotonic()
        deadline, again, every = now + wait, now + ABORT_AGAIN_S, ABORT_AGAIN_S
        budget = link.bytes_in + STALE_STREAM_BYTES
        while (packet := link.receive(deadline, idle)) is not None:
            if packet.seq in asked and packet.type in (R.OK, R.ERROR):
                return True
            if packet.type < R.OK or link.bytes_in > budget:
                continue  # an echo of a command is no sign of a logger
            if keep is not None and packet.type in STREAM_DATA:
                keep(packet)
            now = time.monotonic()
            deadline = now + wait
            if now >= again:
                asked.add(link.send(f.Cmd.ABORT))
                every = min(2 * every, ABORT_AGAIN_MAX_S)
                again = now + every
        return False

    def hello(self):
        """IDENTIFY after ending any stream left running: the first words of a session."""
        self.end_stream()
        return self.identify()

    def set_clock(self, unix_s=None):
        """Set the logger's clock to `unix_s` (default: now), rebuilt on every attempt."""
        def payload():
            now = time.time() if unix_s is None else unix_s
            return f.SetClockArgs.build(dict(unix_ms=round(now * 1000)))
        self._call(f.Cmd.SET_CLOCK, payload)

    def set_baud(self, baud, retries=0):
        """Ask the logger to switch to `baud` (PROTOCOL.md SET_BAUD). The OK comes at the
        old speed; the caller then switches its own end and proves the link (`ping`)."""
        body = f.SetBaudArgs.build(dict(baud=baud))
        return _parse(f.SetBaudArgs, self._call(f.Cmd.SET_BAUD, body, retries=retries)).baud

    def erase_token(self):
        return _parse(f.Token, self._call(f.Cmd.ERASE_TOKEN, expect=R.TOKEN)).token

    # --- actions (not idempotent: a lost reply must not repeat them) ---------------
    def start(self):
        """Open a new flight; returns its number."""
        return _parse(f.StartOk, self._call(f.Cmd.START, retries=0)).flight

    def stop(self):
        """Stop recording; returns Stopped(flight, frames)."""
        ok = _parse(f.StopOk, self._call(f.Cmd.STOP, retries=0))
        return Stopped(flight=ok.flight, frames=ok.frames)

    def mark(self):
        """Record a pilot mark; returns Marked(frame, mark number)."""
        ok = _parse(f.MarkOk, self._call(f.Cmd.MARK, retries=0))
        return Marked(frame=ok.frame, mark=ok.mark)

    def erase(self, through_seq=f.ERASE_ALL, token=None):
        """Erase pages with seq <= through_seq (fetching a token first); returns pages erased."""
        token = self.erase_token() if token is None else token
        body = f.EraseArgs.build(dict(token=token, through_seq=through_seq))
        return _parse(f.EraseOk, self._call(f.Cmd.ERASE, body, retries=0)).pages

    # --- streams -----------------------------------------------------------------------
    def read_pages(self, first_seq, count, chunk=0):
        """Yield (reply type, parsed payload) for PAGE_DATA / NO_PAGE, then READ_DONE."""
        args = f.ReadPagesArgs.build(dict(first_seq=first_seq, count=count, chunk=chunk))
        data = {R.PAGE_DATA: f.PageData, R.NO_PAGE: f.NoPage}
        size = count * (f.PAGE_SIZE + _overhead(f.PAGE_SIZE, chunk))
        return self._stream(f.Cmd.READ_PAGES, args, data, chunk, size)

    def read_memory(self, address, length, chunk=0):
        """Yield (reply type, parsed payload) for MEMORY_DATA, then READ_DONE."""
        args = f.ReadMemoryArgs.build(dict(address=address, length=length, chunk=chunk))
        size = length + _overhead(length, chunk)
        return self._stream(f.Cmd.READ_MEMORY, args, {R.MEMORY_DATA: f.MemoryData}, chunk, size)

    def send_read_pages(self, first_seq, count, chunk=0):
        """Start a READ_PAGES stream without waiting; returns its seq (download.py
        reads the packets itself, from this stream and any it replaced)."""
        args = f.ReadPagesArgs.build(dict(first_seq=first_seq, count=count, chunk=chunk))
        return self.link.send(f.Cmd.READ_PAGES, args)

    def send_read_memory(self, address, length, chunk=0):
        args = f.ReadMemoryArgs.build(dict(address=address, length=length, chunk=chunk))
        return self.link.send(f.Cmd.READ_MEMORY, args)

    def _stream(self, cmd, args, data_types, chunk, expected_bytes):
        """Stream packets of one read; ends at READ_DONE or when the line falls silent.

        The generator ends without READ_DONE when no byte arrives for the stream-gap
        timeout (a lost READ_DONE, or a stream that died), or when the stream runs far
        past its expected length: callers find what is missing and read it again.
        """
        link = self.link
        gap = link.gap_timeout(chunk)
        seq = link.send(cmd, args)
        first_wait = link.reply_timeout(len(args), 0) + gap
        deadline = time.monotonic() + first_wait + \
            STREAM_OVERRUN * expected_bytes * link.byte_time + STREAM_SLACK_S
        idle = first_wait
        while (packet := link.receive(deadline, idle)) is not None:
            if packet.seq != seq:
                continue  # e.g. the last packet of a stream this read replaced
            idle = gap
            if packet.type == R.ERROR:
                raise device_error(packet, cmd)
            if packet.type == R.READ_DONE:
                yield R.READ_DONE, _parse(f.ReadDone, packet)
                return
            if packet.type in data_types:
                yield R(packet.type), _parse(data_types[packet.type], packet)


# What this host knows how to read (formats.py); a logger reporting anything else is refused
_GEOMETRY = (("protocol", f.PROTOCOL_VERSION, "protocol version"),
             ("format", f.FORMAT_VERSION, "format version"),
             ("memory_size", f.MEMORY_SIZE, "memory size"),
             ("page_size", f.PAGE_SIZE, "page size"),
             ("ring_first", f.RING_FIRST, "first ring page"),
             ("ring_pages", f.RING_PAGES, "ring pages"))


def check_identity(ident):
    """`ident` if this host can read that logger, else DeviceError saying what differs."""
    for field, known, what in _GEOMETRY:
        if ident[field] != known:
            raise DeviceError(message=f"logger {ident.logger_id} reports {what} "
                                      f"{ident[field]}; this ledl reads {what} {known} only "
                                      "(docs/FORMAT.md): update ledl or the logger's firmware")
    if ident.max_payload < f.PAGE_SIZE + f.PAGE_DATA_OVERHEAD:
        raise DeviceError(message=f"logger {ident.logger_id} sends at most "
                                  f"{ident.max_payload} bytes a packet; a page needs "
                                  f"{f.PAGE_SIZE + f.PAGE_DATA_OVERHEAD}")
    return ident
