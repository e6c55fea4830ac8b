# The logger: configuration, ring, sampler and recorder wired to a board, and the main
# loop. The board (board_unix.py or board_rp2.py) is the only thing that touches
# hardware; everything here receives it as an object.
import json
import struct
import micropython
from micropython import const
from ledlfw import VERSION, pages
from ledlfw.config import ConfigStore, merge
from ledlfw.ring import Ring, RING_PAGES
from ledlfw.framequeue import FrameQueue
from ledlfw.sampler import Sampler
from ledlfw.recorder import Recorder, RingFull
from ledlfw.panel import LED_IDLE, LED_RECORDING, LED_FAULT, BUTTON_START_STOP, BUTTON_MARK
from ledlfw.filter import ALPHA_NUM, ALPHA_SHIFT, ALPHA, cutoff_hz, group_delay_s
from ledlfw.commands import Server, CommandError, E_RECORDING, E_FULL, \
    E_NOT_RECORDING, E_BUSY

RATE_HZ = const(20)
OVERSAMPLE = const(10)
QUEUE_FRAMES = const(40)  # 2 s of frames between the timer and the main loop


class Logger:
    version = VERSION

    def __init__(self, board):
        self.board = board
        self.store = ConfigStore(board.memory, board.unique_id())
        cfg = self.store.config
        self.ring = Ring(board.memory, cfg["next_seq"], cfg["next_flight"])
        self.recording = False
        self.full = False
        self.flight = 0  # current, else last flight recorded since boot
        self.marks = 0
        self.clock_ms0 = None  # Unix ms at board tick clock_t0, once the clock is set
        self.clock_t0 = 0
        self.boot_ms = board.ticks_ms()
        self._flight_cache = {}
        self._timer_running = False
        self.idle_sampling = False  # the sampler runs for LIVE while not recording
        self._scratch = bytearray(pages.PAGE_SIZE)
        self._build_acquisition()
        self.server = Server(self, board.uart)

    @property
    def config(self):
        return self.store.config

    def _build_acquisition(self):
        cfg = self.config
        self.n_channels = len(cfg["channels"])
        self.board.adc.configure([c["input"] for c in cfg["channels"]])
        self.queue = FrameQueue(self.n_channels, QUEUE_FRAMES)
        self.sampler = Sampler(self.board.adc, [c["input"] for c in cfg["channels"]],
                               OVERSAMPLE, self.queue)
        self.recorder = Recorder(self.board.memory, self.ring, self.n_channels,
                                 cfg["logger_id"])

    # --- clock -----------------------------------------------------------------------
    def set_clock(self, unix_ms):
        self.clock_t0 = self.board.ticks_ms()
        self.clock_ms0 = unix_ms

    def now_ms(self):
        """Unix ms when the clock is set, else ms since boot."""
        t = self.board.ticks_ms()
        if self.clock_ms0 is None:
            return self.board.ticks_diff(t, self.boot_ms)
        return self.clock_ms0 + self.board.ticks_diff(t, self.clock_t0)

    def _rebase_clock(self):
        # ticks_diff is only good for half the tick period (2**29 ms on the board)
        t = self.board.ticks_ms()
        if self.clock_ms0 is not None and self.board.ticks_diff(t, self.clock_t0) > 3600000:
            self.clock_ms0 = self.now_ms()
            self.clock_t0 = t

    # --- recording -------------------------------------------------------------------
    def header_json(self, flight):
        cfg = self.config
        header = {
            "format": pages.FORMAT_VERSION, "fw": VERSION, "logger_id": cfg["logger_id"],
            "flight": flight, "rate_hz": RATE_HZ, "oversample": OVERSAMPLE,
            "adc_bits": 12,
            "filter": {"type": "single-pole IIR", "alpha": [ALPHA_NUM, 1 << ALPHA_SHIFT],
                       "cutoff_hz": round(cutoff_hz(RATE_HZ * OVERSAMPLE, ALPHA), 4),
                       "delay_s": round(group_delay_s(RATE_HZ * OVERSAMPLE, ALPHA), 5)},
            "start_time": None,
            "ring": cfg["ring"], "commit_frames": cfg["commit_frames"],
            "notes": cfg["notes"], "channels": cfg["channels"],
        }
        text = json.dumps(header, separators=(",", ":")).encode()
        if self.clock_ms0 is not None:
            # Written from integers: the board's single-precision floats would round a
            # Unix time to minutes.
            ms = self.now_ms()
            exact = b'"start_time":%d.%03d' % (ms // 1000, ms % 1000)
            text = text.replace(b'"start_time":null', exact)
        return text

    def start(self):
        if self.recording:
            raise CommandError(E_RECORDING, "already recording")
        cfg = self.config
        flight = self.ring.next_flight
        try:
            self.recorder.begin_flight(flight, self.header_json(flight), cfg["ring"],
                                       cfg["commit_frames"], cfg["encoding"])
        except RingFull:
            self.full = True
            raise CommandError(E_FULL, "memory full (stop-when-full mode)")
        self.ring.next_flight = flight + 1
        self.flight = flight
        self.full = False
        self.marks = 0
        self.queue.clear()
        self.sampler.begin()
        self.idle_sampling = False
        self.recording = True
        self.board.led(LED_RECORDING)
        return flight

    def stop(self):
        if not self.recording:
            raise CommandError(E_NOT_RECORDING, "not recording")
        self.sampler.end()
        self.drain()
        self._finish()
        return self.flight, self.recorder.committed_end

    def _finish(self):
        rec = self.recorder
        if self.recording:
            end = self.sampler.frame
            if end > rec.next_frame:  # frames lost at the very end
                rec.add_event(rec.next_frame, pages.EV_GAP, 0, end - rec.next_frame)
                rec.next_frame = end
            rec.end_flight(end)
        self.recording = False
        self.sampler.end()
        self.board.led(LED_IDLE)
        if self.server.live is not None:
            self.live_sampling(True)

    def mark(self, source):
        if not self.recording:
            raise CommandError(E_NOT_RECORDING, "not recording")
        self.drain()  # keep events in frame order with the frames around them
        self.marks += 1
        frame = self.sampler.frame
        self.recorder.add_event(frame, pages.EV_MARK, source, self.marks)
        return frame, self.marks

    @micropython.native
    def drain(self):
        """Move queued frames into pages (the main loop's share of recording)."""
        q = self.queue
        rec = self.recorder
        n = self.n_channels
        live = self.server.live
        while q.tail != q.head:
            slot = q.tail
            if not self.idle_sampling:
                try:
                    rec.add_frame(q.frame[slot], q.samples, slot * n)
                except RingFull:
                    self.full = True
                    self.sampler.end()
                    self.recording = False
                    rec.close_page()
                    self.board.led(LED_FAULT)
                    q.clear()
                    if live is not None:
                        self.live_sampling(True)
                    return
            if live is not None:  # after the recorder: LIVE never holds a frame up
                live.offer(q.frame[slot], q.samples, slot * n, self.recording,
                           self.sampler.gaps)
            q.release()

    def live_sampling(self, on):
        """Keep the sampler running for LIVE while not recording (frames go to the
        stream only), or stop it when LIVE ends and nothing is being recorded."""
        if self.recording:
            return
        if on and not self.idle_sampling:
            self.queue.clear()
            self.sampler.begin()
            self.idle_sampling = True
        elif not on and self.idle_sampling:
            self.sampler.end()
            self.queue.clear()
            self.idle_sampling = False

    # --- state -----------------------------------------------------------------------
    def dropped(self):
        return self.sampler.gaps

    def status_bytes(self):
        used = self.ring.used()
        flights = self.ring.flights()
        clock = self.now_ms()
        frames = self.recorder.committed_end if self.flight else 0
        return struct.pack("<BBBBHHHHIIIIQI", self.recording, self.config["ring"],
                           self.full, self.clock_ms0 is not None, self.flight,
                           len(flights), used, RING_PAGES - used, self.ring.next_seq,
                           self.ring.oldest_seq(), frames, self.dropped(), clock,
                           self.board.ticks_diff(self.board.ticks_ms(), self.boot_ms)
                           & 0xFFFFFFFF)

    def flight_list(self):
        """[(flight, flags, first_seq, last_seq, n_pages, frames)] oldest first."""
        out = []
        for flight, first, last, n_pages, has_header in self.ring.flights():
            flags = 1 if has_header else 0
            if self.recording and flight == self.flight:
                frames, ended = self.recorder.committed_end, False
                flags |= 4
            else:
                frames, ended = self._flight_end(flight, last)
            if ended:
                flags |= 2
            out.append((flight, flags, first, last, n_pages, frames))
        return out

    def _flight_end(self, flight, last_seq):
        """(frames, ended) of a finished flight, from its last page."""
        key = (flight, last_seq)
        hit = self._flight_cache.get(key)
        if hit is None:
            page = self._scratch
            self.board.memory.read(pages.PAGE_SIZE * (1 + last_seq % RING_PAGES), page)
            at = pages.newest_slot(page)
            frames, ended = 0, False
            if at >= 0:
                n_frames, _len, n_events, _c = pages.slot_fields(page, at)
                kind, _e, _n, _l, _f, _s, first_frame = pages.fixed_fields(page)
                frames = first_frame + n_frames
                for ev in pages.events(page, n_events):
                    if ev[1] == pages.EV_END:
                        ended, frames = True, max(frames, ev[0])
            hit = self._flight_cache[key] = (frames, ended)
        return hit

    def set_config(self, changes):
        if self.recording:
            raise CommandError(E_BUSY, "stop recording first")
        cfg = merge(self.config, changes)
        self.server.live_stop()  # its frames would change shape; the host asks again
        self.store.save(cfg)
        self._build_acquisition()
        if self._timer_running:  # the timer must call the new sampler, not the old one
            self.start_timer()
        return cfg

    def erase(self, through_seq):
        cfg = dict(self.config)
        cfg["next_seq"] = self.ring.next_seq
        cfg["next_flight"] = self.ring.next_flight
        self.store.save(cfg)  # numbers keep growing even if every page goes
        keep = self.flight if self.recording else -1
        self._flight_cache = {}
        self.full = False
        return self.ring.erase(through_seq, keep)

    # --- buttons and the main loop ---------------------------------------------------
    def buttons(self):
        pressed = self.board.buttons()
        try:
            if pressed & BUTTON_START_STOP:
                if self.recording:
                    self.stop()
                else:
                    self.start()
            if pressed & BUTTON_MARK and self.recording:
                self.mark(pages.SRC_BUTTON)
        except CommandError:
            self.board.led(LED_FAULT)

    def service(self):
        """One pass of the main loop's work: frames, buttons, the command link."""
        self.drain()
        self.buttons()
        self.server.poll()
        self._rebase_clock()

    def start_timer(self):
        self._timer_running = True
        self.board.start_timer(RATE_HZ * OVERSAMPLE, self.sampler.tick)

    def run(self):
        self.start_timer()
        while True:
            # wake early for UART input; never sleep past a few frames of queue
            self.board.idle(2 if self.server.busy() else 5 if self.server.live else 20)
            self.service()
