"""A small protocol-level stand-in for the logger, on the master side of a pty.

Serves a memory image the way PROTOCOL.md says (IDENTIFY, LIST_FLIGHTS, READ_PAGES,
READ_MEMORY, START/STOP/MARK, PING), with fault injection for the download tests. The
host opens the pty's slave path through serial_for_url, exactly as it would a device.
The end-to-end tests against the real firmware and simulator are separate.
"""
import os
import select
import struct
import threading
import tty

from ledl.link.framing import Receiver
from pagebuilder import packet

PAGE = 2048


class FakeLogger:
    memory_size = 524288  # the geometry IDENTIFY reports (a test may change it)
    page_size = PAGE

    def __init__(self, memory, logger_id=0x12345678):
        self.memory = bytearray(memory)
        self.logger_id = logger_id
        self.corrupt_once = set()  # page seqs whose first PAGE_DATA packet is corrupted
        self.lose_done_once = False  # swallow the next READ_DONE
        self.corrupt_offset = 20  # byte of the packet flipped by corrupt_once (5: length)
        self.corrupt_mask = 0x01  # bits flipped there (one bit is repaired by the host)
        self.commands = []  # (type, payload) received, for assertions
        self.master, slave = os.openpty()
        tty.setraw(slave)
        tty.setraw(self.master)
        self.port = os.ttyname(slave)
        self._slave = slave  # kept open so the master never sees EIO between opens
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def close(self):
        self._stop.set()
        self._thread.join(timeout=5)
        os.close(self.master)
        os.close(self._slave)

    # --- memory view -----------------------------------------------------------------
    def ring_pages(self):
        """{seq: (flight, kind, first_frame)} of pages with the magic."""
        out = {}
        for index in range(1, 256):
            head = self.memory[index * PAGE:index * PAGE + 24]
            if head[:4] == b"LEDP":
                _, _, kind, _, _, _, flight, _, seq, first = struct.unpack("<4sBBBBIHHII", head)
                out[seq] = (flight, kind, first)
        return out

    def page(self, seq):
        address = PAGE * (1 + seq % 255)
        raw = bytes(self.memory[address:address + PAGE])
        return raw if raw[:4] == b"LEDP" and struct.unpack_from("<I", raw, 16)[0] == seq else None

    def flights(self):
        groups = {}
        for seq, (flight, kind, _) in sorted(self.ring_pages().items()):
            g = groups.setdefault(flight, dict(seqs=[], header=False))
            g["seqs"].append(seq)
            g["header"] |= kind == 1
        body = struct.pack("<H", len(groups))
        for flight, g in groups.items():
            flags = 1 if g["header"] else 0
            body += struct.pack("<HBBIIHHI", flight, flags | 2, 0, g["seqs"][0], g["seqs"][-1],
                                len(g["seqs"]), 0, 0)
        return body

    # --- serving ---------------------------------------------------------------------
    def _send(self, ptype, seq, payload=b""):
        self._write(packet(ptype, seq, payload))

    def _write(self, data):
        view = memoryview(data)
        while view:
            n = os.write(self.master, view)
            view = view[n:]

    def _serve(self):
        rx = Receiver()
        while not self._stop.is_set():
            ready, _, _ = select.select([self.master], [], [], 0.02)
            if not ready:
                continue
            try:
                rx.feed(os.read(self.master, 4096))
            except OSError:
                return
            while (pkt := rx.next_packet()) is not None:
                self.commands.append((pkt.type, pkt.payload))
                self._answer(pkt)

    def _answer(self, pkt):
        t, s, p = pkt.type, pkt.seq, pkt.payload
        if t == 0x01:
            ident = struct.pack("<IBBBBIHHHH", self.logger_id, 1, 1, 16, 0, self.memory_size,
                                self.page_size, 1, 255, 4112)
            self._send(0x81, s, ident + b"0.1.0-fake")
        elif t == 0x03:
            self._send(0x83, s, self.flights())
        elif t == 0x04:
            self._read_pages(s, *struct.unpack("<IHH", p))
        elif t == 0x05:
            self._read_memory(s, *struct.unpack("<IIH", p))
        elif t == 0x06:
            self._send(0x80, s, struct.pack("<H", 7))
        elif t == 0x07:
            self._send(0x80, s, struct.pack("<HI", 7, 1234))
        elif t == 0x08:
            self._send(0xFF, s, bytes([7]) + b"not recording")
        elif t == 0x0F:
            self._send(0x8F, s, p)
        else:
            self._send(0xFF, s, bytes([1]))

    def _read_pages(self, s, first, count, chunk):
        chunk = chunk or PAGE
        packets = missing = 0
        for seq in range(first, first + count):
            raw = self.page(seq)
            if raw is None:
                self._send(0x86, s, struct.pack("<I", seq))
                packets, missing = packets + 1, missing + 1
                continue
            for offset in range(0, PAGE, chunk):
                data = packet(0x84, s, struct.pack("<IH", seq, offset) + raw[offset:offset + chunk])
                if seq in self.corrupt_once:
                    self.corrupt_once.discard(seq)
                    k = self.corrupt_offset
                    data = data[:k] + bytes([data[k] ^ self.corrupt_mask]) + data[k + 1:]
                self._write(data)
                packets += 1
        if self.lose_done_once:
            self.lose_done_once = False
            return
        self._send(0x85, s, struct.pack("<HHB", packets, missing, 0))

    def _read_memory(self, s, address, length, chunk):
        chunk = chunk or PAGE
        n = 0
        for a in range(address, address + length, chunk):
            end = min(a + chunk, address + length)
            self._send(0x87, s, struct.pack("<I", a) + bytes(self.memory[a:end]))
            n += 1
        self._send(0x85, s, struct.pack("<HHB", n, 0, 0))
