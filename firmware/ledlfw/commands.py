# The command protocol served on the data UART (docs/PROTOCOL.md).
#
# Replies and read streams share the UART: a reply waits at most for the stream packet
# being sent, then goes out before the stream's next packet. Every handler checks its
# arguments before it changes anything; an exception in a handler becomes an ERROR
# reply, never a crash, and received bytes are never evaluated.
import json
import struct
from micropython import const
from ledlfw import pages, protocol, live as live_mod
from ledlfw.ring import page_address, NO_SEQ
from ledlfw.config import ConfigError, MAX_JSON

PROTOCOL_VERSION = const(1)

# commands
IDENTIFY = const(0x01)
STATUS = const(0x02)
LIST_FLIGHTS = const(0x03)
READ_PAGES = const(0x04)
READ_MEMORY = const(0x05)
START = const(0x06)
STOP = const(0x07)
MARK = const(0x08)
SET_CLOCK = const(0x09)
GET_CONFIG = const(0x0A)
SET_CONFIG = const(0x0B)
ERASE_TOKEN = const(0x0C)
ERASE = const(0x0D)
ABORT = const(0x0E)
PING = const(0x0F)
SET_BAUD = const(0x10)
LIVE = const(0x11)
# replies
R_OK = const(0x80)
R_IDENTITY = const(0x81)
R_STATUS = const(0x82)
R_FLIGHTS = const(0x83)
R_PAGE_DATA = const(0x84)
R_READ_DONE = const(0x85)
R_NO_PAGE = const(0x86)
R_MEMORY_DATA = const(0x87)
R_CONFIG = const(0x88)
R_TOKEN = const(0x89)
R_PONG = const(0x8F)
R_ERROR = const(0xFF)
# error codes
E_UNKNOWN = const(1)
E_BAD_ARGS = const(2)
E_BUSY = const(3)
E_BAD_TOKEN = const(4)
E_BAD_CONFIG = const(5)
E_FULL = const(6)
E_NOT_RECORDING = const(7)
E_RECORDING = const(8)

TOKEN_LIFE_MS = const(30000)
RX_SILENCE_MS = const(200)  # a partial packet older than this is dropped
FLIGHTS_PER_REPLY = const(128)  # LIST_FLIGHTS pages through more with its start index
_REPLY_MAX = const(2 + 20 * FLIGHTS_PER_REPLY)  # also holds CONFIG (up to ~1.5 KB)
DEFAULT_BAUD = const(9600)  # every boot, and every fallback
BAUDS = (9600, 57600, 115200, 230400)  # what SET_BAUD accepts
PROBATION_MS = const(2000)  # a new baud needs a good packet this soon, else 9600
IDLE_REVERT_MS = const(60000)  # off 9600 and nothing heard or sent this long: 9600


class CommandError(Exception):
    def __init__(self, code, message=""):
        super().__init__(message)
        self.code = code
        self.message = message


class _Stream:
    def __init__(self, kind, seq, cur, end, chunk):
        self.kind = kind  # READ_PAGES or READ_MEMORY
        self.seq = seq  # the command's packet seq, echoed
        self.cur = cur  # page seq, or memory address
        self.end = end
        self.chunk = chunk
        self.offset = 0  # within the current page
        self.packets = 0
        self.missing = 0


class Server:
    def __init__(self, logger, uart):
        self.logger = logger
        self.uart = uart
        self.rx = protocol.Receiver()
        self.rx_last_ms = 0
        self.tx = bytearray(protocol.OVERHEAD + protocol.MAX_PAYLOAD)
        self.reply = bytearray(protocol.OVERHEAD + _REPLY_MAX)
        self.reply_len = 0  # a framed reply waiting to go out
        self.out = None  # memoryview of the packet on the wire, or None
        self.out_pos = 0
        self.stream = None
        self.token = None
        self.token_ms = 0
        self.baud = DEFAULT_BAUD
        self.new_baud = 0  # a SET_BAUD waiting for its OK to leave the UART
        self.probation = False  # switched, no good packet at the new baud yet
        self.good_ms = 0  # when the last good packet arrived (or the baud changed)
        self.live = None  # a running LIVE stream (live.Live), or None
        self.handlers = {
            IDENTIFY: self.identify, STATUS: self.status, LIST_FLIGHTS: self.list_flights,
            READ_PAGES: self.read_pages, READ_MEMORY: self.read_memory,
            START: self.start, STOP: self.stop, MARK: self.mark,
            SET_CLOCK: self.set_clock, GET_CONFIG: self.get_config,
            SET_CONFIG: self.set_config, ERASE_TOKEN: self.erase_token,
            ERASE: self.erase, ABORT: self.abort, PING: self.ping,
            SET_BAUD: self.set_baud, LIVE: self.live_cmd,
        }

    # --- the UART --------------------------------------------------------------------
    def poll(self):
        """Read what arrived, answer whole packets, keep the transmitter busy."""
        lg = self.logger
        now = lg.board.ticks_ms()
        k = self.uart.readinto(self.rx.space())
        if k:
            self.rx.added(k)
            self.rx_last_ms = now
        elif self.rx.n and lg.board.ticks_diff(now, self.rx_last_ms) > RX_SILENCE_MS:
            self.rx.clear()
        while not self.reply_len:
            pkt = self.rx.packet()
            if pkt is None:
                break
            self.good_ms = now
            self.probation = False
            if self.live is not None:
                self.live.heard_ms = now
            self.handle(*pkt)
        if self.live is not None and \
                lg.board.ticks_diff(now, self.live.heard_ms) > live_mod.TIMEOUT_MS:
            self.live_stop()  # the host went away
        self.pump()
        if self.new_baud or self.baud != DEFAULT_BAUD:
            self._baud_duty(now)

    def busy(self):
        """True while something waits to be sent."""
        return self.out is not None or self.reply_len > 0 or self.stream is not None

    def pump(self):
        while True:
            if self.out is None:
                if self.reply_len:
                    self.out = memoryview(self.reply)[0:self.reply_len]
                    self.reply_len = 0
                elif self.stream is not None:
                    n = self._stream_packet()
                    self.out = memoryview(self.tx)[0:n]
                elif self.live is not None and self.live.pending:
                    n = self.live.build()
                    self.out = memoryview(self.live.buf)[0:n]
                else:
                    return
                self.out_pos = 0
            n = self.uart.write(self.out[self.out_pos:])
            if not n:
                return
            self.out_pos += n
            if self.out_pos < len(self.out):
                return
            self.out = None

    def handle(self, ptype, seq, payload):
        handler = self.handlers.get(ptype)
        try:
            if handler is None:
                raise CommandError(E_UNKNOWN, "unknown command")
            handler(seq, payload)
        except CommandError as e:
            self.send(R_ERROR, seq, bytes([e.code]) + e.message.encode())
        except Exception as e:  # a bug must not stop the logger; report it
            self.send(R_ERROR, seq, bytes([E_BAD_ARGS]) + str(e).encode()[:100])

    def send(self, ptype, seq, payload=b""):
        n = len(payload)
        self.reply[protocol.HEAD:protocol.HEAD + n] = payload
        self.reply_len = protocol.finish_packet(self.reply, ptype, seq, n)

    # --- commands --------------------------------------------------------------------
    @staticmethod
    def _args(payload, fmt):
        if len(payload) != struct.calcsize(fmt):
            raise CommandError(E_BAD_ARGS, "bad payload length")
        return struct.unpack(fmt, payload)

    def identify(self, seq, payload):
        self._args(payload, "")
        lg = self.logger
        mem = lg.board.memory
        head = struct.pack("<IBBBBIHHHH", lg.config["logger_id"], PROTOCOL_VERSION,
                           pages.FORMAT_VERSION, lg.n_channels, lg.board.board_id,
                           mem.size, pages.PAGE_SIZE, 1, 255, protocol.MAX_PAYLOAD)
        self.send(R_IDENTITY, seq, head + lg.version.encode())

    def status(self, seq, payload):
        self._args(payload, "")
        self.send(R_STATUS, seq, self.logger.status_bytes())

    def list_flights(self, seq, payload):
        start, = self._args(payload, "<H") if len(payload) else (0,)
        entries = self.logger.flight_list()[start:start + FLIGHTS_PER_REPLY]
        out = bytearray(2 + 20 * len(entries))
        struct.pack_into("<H", out, 0, len(entries))
        for i, e in enumerate(entries):
            struct.pack_into("<HBBIIHHI", out, 2 + 20 * i, e[0], e[1], 0, e[2], e[3], e[4],
                             0, e[5])
        self.send(R_FLIGHTS, seq, out)

    def _chunk(self, chunk, largest):
        if chunk == 0:
            return largest
        if not 16 <= chunk <= 4096:
            raise CommandError(E_BAD_ARGS, "chunk must be 16..4096 or 0")
        return min(chunk, largest)

    def read_pages(self, seq, payload):
        first, count, chunk = self._args(payload, "<IHH")
        if first + count > NO_SEQ:
            raise CommandError(E_BAD_ARGS, "seq range")
        chunk = self._chunk(chunk, pages.PAGE_SIZE)
        self.live_stop()  # a download needs the line
        self.stream = _Stream(READ_PAGES, seq, first, first + count, chunk)

    def read_memory(self, seq, payload):
        address, length, chunk = self._args(payload, "<IIH")
        if address + length > self.logger.board.memory.size:
            raise CommandError(E_BAD_ARGS, "outside the memory")
        chunk = self._chunk(chunk, 4096)
        self.live_stop()
        self.stream = _Stream(READ_MEMORY, seq, address, address + length, chunk)

    def abort(self, seq, payload):
        self._args(payload, "")
        self.stream = None  # an aborted stream ends without READ_DONE
        self.live_stop()
        self.send(R_OK, seq)

    def start(self, seq, payload):
        self._args(payload, "")
        self.send(R_OK, seq, struct.pack("<H", self.logger.start()))

    def stop(self, seq, payload):
        self._args(payload, "")
        flight, frames = self.logger.stop()
        self.send(R_OK, seq, struct.pack("<HI", flight, frames))

    def mark(self, seq, payload):
        self._args(payload, "")
        frame, number = self.logger.mark(pages.SRC_HOST)
        self.send(R_OK, seq, struct.pack("<IH", frame, number))

    def set_clock(self, seq, payload):
        unix_ms, = self._args(payload, "<Q")
        self.logger.set_clock(unix_ms)
        self.send(R_OK, seq)

    def get_config(self, seq, payload):
        self._args(payload, "")
        self.send(R_CONFIG, seq, json.dumps(self.logger.config).encode())

    def set_config(self, seq, payload):
        if len(payload) > MAX_JSON:
            raise CommandError(E_BAD_CONFIG, "configuration too long")
        try:
            changes = json.loads(bytes(payload))
            cfg = self.logger.set_config(changes)
        except ValueError:
            raise CommandError(E_BAD_CONFIG, "not JSON")
        except ConfigError as e:
            raise CommandError(E_BAD_CONFIG, str(e))
        self.send(R_CONFIG, seq, json.dumps(cfg).encode())

    def erase_token(self, seq, payload):
        self._args(payload, "")
        lg = self.logger
        self.token = lg.board.random32() | 1  # never 0
        self.token_ms = lg.board.ticks_ms()
        self.send(R_TOKEN, seq, struct.pack("<I", self.token))

    def erase(self, seq, payload):
        token, through = self._args(payload, "<II")
        lg = self.logger
        good = self.token is not None and token == self.token and \
            lg.board.ticks_diff(lg.board.ticks_ms(), self.token_ms) < TOKEN_LIFE_MS
        self.token = None  # one try per token
        if not good:
            raise CommandError(E_BAD_TOKEN, "erase needs a fresh token")
        self.send(R_OK, seq, struct.pack("<H", lg.erase(through)))

    def ping(self, seq, payload):
        if len(payload) > 64:
            raise CommandError(E_BAD_ARGS, "ping payload at most 64 bytes")
        self.send(R_PONG, seq, payload)

    def set_baud(self, seq, payload):
        baud, = self._args(payload, "<I")
        if baud not in BAUDS or not hasattr(self.uart, "set_baud"):
            raise CommandError(E_BAD_ARGS, "baud not offered")
        self.stream = None  # its packets would be garbled by the switch
        self.live_stop()
        self.send(R_OK, seq, payload)  # at the old baud
        self.new_baud = baud

    def live_cmd(self, seq, payload):
        """LIVE rate: push frames (live.py); 0 stops. OK: rate, n_channels, battery_mv."""
        rate, = self._args(payload, "<B")
        lg = self.logger
        if rate:
            s, problem = live_mod.arm(self.live, seq, rate, lg.n_channels, self.baud,
                                      lg.board.ticks_ms())
            if problem:
                raise CommandError(E_BAD_ARGS, problem)
            self.live = s
            lg.live_sampling(True)
        else:
            self.live_stop()
        battery = lg.board.battery_mv() if hasattr(lg.board, "battery_mv") else 0
        self.send(R_OK, seq, struct.pack("<BBH", rate, lg.n_channels,
                                         max(0, min(battery, 0xFFFF))))

    def live_stop(self):
        if self.live is not None:
            self.live = None
            self.logger.live_sampling(False)

    def _baud_duty(self, now):
        """Switch once the OK of SET_BAUD is out; fall back to 9600 when the new
        speed hears nothing (probation), or when a host left it there and went away."""
        lg = self.logger
        if self.new_baud:
            if self.out is None and not self.reply_len:
                self._switch(self.new_baud, now)
                self.probation = self.baud != DEFAULT_BAUD
            return
        quiet = lg.board.ticks_diff(now, self.good_ms)
        if self.probation:
            if quiet > PROBATION_MS:
                self._switch(DEFAULT_BAUD, now)
                self.probation = False
        elif self.busy():
            self.good_ms = now  # streaming: the link is in use
        elif quiet > IDLE_REVERT_MS:
            self._switch(DEFAULT_BAUD, now)

    def _switch(self, baud, now):
        self.uart.set_baud(baud)  # the board lets its transmit FIFO drain first
        self.baud = baud
        self.new_baud = 0
        self.good_ms = now
        self.rx.clear()  # bytes heard at the old speed

    # --- read streams ----------------------------------------------------------------
    def _done(self, s):
        struct.pack_into("<HHB", self.tx, protocol.HEAD, s.packets & 0xFFFF, s.missing, 0)
        self.stream = None
        return protocol.finish_packet(self.tx, R_READ_DONE, s.seq, 5)

    def _stream_packet(self):
        """Build the stream's next packet in self.tx; returns its length."""
        s = self.stream
        mem = self.logger.board.memory
        tx = self.tx
        mv = memoryview(tx)
        if s.cur >= s.end:
            return self._done(s)
        s.packets += 1
        if s.kind == READ_MEMORY:
            n = min(s.chunk, s.end - s.cur)
            struct.pack_into("<I", tx, protocol.HEAD, s.cur)
            mem.read(s.cur, mv[protocol.HEAD + 4:protocol.HEAD + 4 + n])
            s.cur += n
            return protocol.finish_packet(tx, R_MEMORY_DATA, s.seq, 4 + n)
        addr = page_address(s.cur)
        if s.offset == 0 and not self._page_there(addr, s.cur):
            s.missing += 1
            struct.pack_into("<I", tx, protocol.HEAD, s.cur)
            s.cur += 1
            return protocol.finish_packet(tx, R_NO_PAGE, s.seq, 4)
        n = min(s.chunk, pages.PAGE_SIZE - s.offset)
        struct.pack_into("<IH", tx, protocol.HEAD, s.cur, s.offset)
        mem.read(addr + s.offset, mv[protocol.HEAD + 6:protocol.HEAD + 6 + n])
        s.offset += n
        if s.offset >= pages.PAGE_SIZE:
            s.offset = 0
            s.cur += 1
        return protocol.finish_packet(tx, R_PAGE_DATA, s.seq, 6 + n)

    def _page_there(self, addr, seq):
        head = memoryview(self.tx)[protocol.HEAD:protocol.HEAD + pages.FIXED_SIZE]
        self.logger.board.memory.read(addr, head)
        return head[0:4] == pages.MAGIC and \
            struct.unpack_from("<I", head, pages.OFF_SEQ)[0] == seq
