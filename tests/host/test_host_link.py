"""Packet framing and the resynchronising receiver (PROTOCOL.md "Packets")."""
import random
import time

import pytest
import serial
from hypothesis import given, settings
from hypothesis import strategies as st

import pagebuilder as pb
from ledl import formats as f
from ledl.errors import DeviceError, LinkError
from ledl.link.framing import Packet, Receiver, encode_packet
from ledl.link.port import Link, TraceLog


def packets_in(data, chunk=None):
    rx, out = Receiver(), []
    step = chunk or len(data) or 1
    for i in range(0, len(data), step):
        rx.feed(data[i:i + step])
        while (p := rx.next_packet()) is not None:
            out.append(p)
    while rx.partial:  # the line goes silent: give up on the front packet, rescan
        rx.drop_first()
        while (p := rx.next_packet()) is not None:
            out.append(p)
    return out


SAMPLE = [Packet(0x84, 3, bytes(range(256)) * 8), Packet(0x85, 3, b"\x01\x00\x00\x00\x00"),
          Packet(0x80, 200, b""), Packet(0xFF, 7, b"\x02bad")]


def test_encoding_matches_the_document():
    assert encode_packet(0x81, 9, b"xyz") == pb.packet(0x81, 9, b"xyz")
    with pytest.raises(ValueError):
        encode_packet(0x84, 1, bytes(f.MAX_PAYLOAD + 1))


def test_concatenated_packets_any_split():
    data = b"".join(encode_packet(p.type, p.seq, p.payload) for p in SAMPLE)
    for chunk in (1, 7, 64, None):
        assert packets_in(data, chunk) == SAMPLE


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=300), st.binary(max_size=300), st.integers(0, 3))
def test_found_after_random_garbage(before, between, which):
    good = SAMPLE[which]
    data = before + encode_packet(good.type, good.seq, good.payload) + between
    data += encode_packet(0x80, 1, b"end")
    got = packets_in(data, 13)
    assert good in got and got[-1] == Packet(0x80, 1, b"end")


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2063), st.integers(1, 20))
def test_lost_bytes_cost_only_that_packet(position, count):
    first = encode_packet(0x84, 1, bytes(range(256)) * 8)
    damaged = first[:position] + first[position + count:]
    data = damaged + encode_packet(0x84, 2, b"second") + encode_packet(0x85, 2, b"done!")
    got = packets_in(data, 100)
    assert got[-2:] == [Packet(0x84, 2, b"second"), Packet(0x85, 2, b"done!")]


def test_packet_hidden_in_a_bad_length_is_found():
    # A fake header claims a huge length; the real packet starts inside it.
    data = b"\xeb\x90\x84\x01\xff\xff" + encode_packet(0x80, 5, b"ok")
    assert packets_in(data) == [Packet(0x80, 5, b"ok")]
    # A plausible length swallowing the next packet: its CRC fails, the scan goes on.
    data = b"\xeb\x90\x84\x01\x20\x00" + encode_packet(0x80, 6, b"x" * 40)
    assert packets_in(data) == [Packet(0x80, 6, b"x" * 40)]


def test_flipped_bit_rejects_packet():
    data = bytearray(encode_packet(0x84, 1, b"payload"))
    data[8] ^= 4
    rx = Receiver()
    rx.feed(bytes(data))
    assert rx.next_packet() is None and rx.bad_packets == 1


def test_half_sync_at_buffer_end_kept():
    packet = encode_packet(0x80, 5, b"ok")
    rx = Receiver()
    rx.feed(b"junk" + packet[:1])
    assert rx.next_packet() is None
    rx.feed(packet[1:])
    assert rx.next_packet() == Packet(0x80, 5, b"ok")


def loop_link(baud=1_000_000, trace=None):
    return Link(serial.serial_for_url("loop://", baudrate=baud, timeout=0.05), trace)


def test_loop_url_garbage_then_packets():
    link = loop_link()
    rng = random.Random(4)
    garbage = bytes(rng.randrange(256) for _ in range(500))
    link.port.write(garbage + encode_packet(0x81, 9, b"id") + encode_packet(0x85, 9, b"done"))
    deadline = time.monotonic() + 2
    assert link.receive(deadline) == Packet(0x81, 9, b"id")
    assert link.receive(deadline) == Packet(0x85, 9, b"done")


def test_timeouts_follow_baud():
    link = loop_link(baud=9600)
    assert link.byte_time == pytest.approx(10 / 9600)
    assert link.reply_timeout(0, 40) == pytest.approx(60 * 10 / 9600 + 0.25)
    assert link.gap_timeout(2048) == pytest.approx(0.1 + 2064 * 10 / 9600)
    fast = loop_link(baud=115200)
    assert fast.gap_timeout(2048) < link.gap_timeout(2048)


def test_command_error_reply_is_device_error():
    link = loop_link()
    # loop:// echoes: pre-load the reply the "logger" would send to the next seq (1).
    link.port.write(encode_packet(0xFF, 1, b"\x03recording"))
    with pytest.raises(DeviceError) as info:
        link.command(f.Cmd.START, retries=0)
    assert info.value.code == 3 and "BUSY" in str(info.value) and "recording" in str(info.value)


def test_command_skips_stale_seqs_and_returns_reply():
    link = loop_link()
    link.port.write(encode_packet(0x84, 200, b"old stream") + encode_packet(0x81, 1, b"me"))
    reply = link.command(f.Cmd.IDENTIFY, expect=(f.Reply.IDENTITY,))
    assert reply == Packet(0x81, 1, b"me")


def test_command_without_reply_is_link_error_after_retries():
    lines = []
    link = loop_link(trace=lambda d, p: lines.append((d, p.type)))
    with pytest.raises(LinkError, match="2 attempt"):
        link.command(f.Cmd.STATUS, retries=1)
    sent = [t for d, t in lines if d == "send"]
    assert sent == [f.Cmd.STATUS, f.Cmd.STATUS]


def test_trace_log_lines():
    import io

    buf = io.StringIO()
    link = loop_link(trace=TraceLog(buf))
    link.send(f.Cmd.PING, b"hello")
    link.receive(time.monotonic() + 1)  # loop:// hands it back
    text = buf.getvalue()
    assert "-> PING seq=1 len=5" in text and "<- PING seq=1" in text


def test_open_bad_port_is_link_error(tmp_path):
    with pytest.raises(LinkError, match="cannot open"):
        Link.open(str(tmp_path / "no-such-port"))


def test_silence_drops_a_packet_that_never_completes():
    link = loop_link()
    # A broken header whose length swallows the real packet that follows it; only the
    # line going silent (gap timeout, ~0.12 s at 1 Mbaud) lets the receiver move on.
    link.port.write(b"\xeb\x90\x84\x01\x40\x00" + encode_packet(0x80, 1, b"ok"))
    start = time.monotonic()
    assert link.receive(start + 5) == Packet(0x80, 1, b"ok")
    assert time.monotonic() - start < 2


class StaleStream:
    """The far end of a pty behind a deep buffer: a dead host's stream drains for
    `seconds` (one packet per `every` s) before the OK to the first ABORT comes out."""

    def __init__(self, seconds, every=0.05):
        import os
        import threading
        import tty

        self.master, self._slave = os.openpty()  # the slave stays open: no EIO between
        tty.setraw(self.master)
        tty.setraw(self._slave)
        self.path = os.ttyname(self._slave)
        self.seconds, self.every, self.aborts = seconds, every, []
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        import os
        import select

        from ledl.link.framing import Receiver

        rx, t0, n = Receiver(), time.monotonic(), 0
        while time.monotonic() - t0 < self.seconds + 1:
            if select.select([self.master], [], [], self.every)[0]:
                rx.feed(os.read(self.master, 256))
                while (p := rx.next_packet()) is not None:
                    self.aborts.append(p.seq)
            if time.monotonic() - t0 < self.seconds:
                body = f.PageData.build(dict(seq=5, offset=256 * (n % 8), data=bytes(256)))
                os.write(self.master, encode_packet(f.Reply.PAGE_DATA, 77, body))
                n += 1
            elif self.aborts:
                os.write(self.master, encode_packet(f.Reply.OK, self.aborts[0]))
                return

    def close(self):
        import os

        self.thread.join(5)
        os.close(self.master)
        os.close(self._slave)


def test_an_abort_answered_behind_a_deep_buffer_is_waited_for(monkeypatch):
    from ledl.link import client as client_mod

    monkeypatch.setattr(client_mod, "ABORT_AGAIN_S", 0.4)  # a lost ABORT is sent again
    stale = StaleStream(seconds=2.0)  # ~4 times the wait for one packet at 115200 baud
    kept = []
    with client_mod.Client.open(stale.path, 115200) as client:
        assert client.end_stream(keep=kept.append)
    stale.close()
    assert len(kept) >= 20 and all(p.type == f.Reply.PAGE_DATA for p in kept)
    assert len(stale.aborts) >= 2  # sent again while the stream flowed
