"""The firmware's golden LIVE exchanges (tests/golden/exchanges.json) read with the host's
declarations (formats.LiveOk, LiveFrame, unpack12): both ends agree on PROTOCOL.md "LIVE"."""
import json
from pathlib import Path

from ledl import formats as f
from ledl.link.framing import Receiver

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "exchanges.json"
EXCHANGES = {x["name"]: x for x in json.loads(GOLDEN.read_text())}


def _replies(name):
    rx = Receiver()
    for hexpkt in EXCHANGES[name]["replies"]:
        rx.feed(bytes.fromhex(hexpkt))
    out = []
    while (p := rx.next_packet()) is not None:
        out.append(p)
    assert len(out) == len(EXCHANGES[name]["replies"])
    return out


def _golden_levels(frame):
    # make_golden.py's _levels at the frame's tick (every input its own pattern)
    tick = 10 * frame
    return [(tick * (i + 1) * 7 + i * 251) % 4096 if i < 15 else 4095 for i in range(16)]


def test_live_ok_then_frames_at_twenty_a_second():
    ok, *frames = _replies("live")
    assert ok.type == f.Reply.OK
    assert f.LiveOk.parse(ok.payload) == dict(rate=20, n_channels=16, battery_mv=0)
    assert len(frames) == 6 and all(p.type == f.Reply.LIVE_FRAME for p in frames)
    parsed = [f.LiveFrame.parse(p.payload) for p in frames]
    assert [x.frame for x in parsed] == list(range(6))
    assert all(len(p.payload) == f.live_payload_size(16) for p in frames)
    assert all(not x.info.recording and x.info.gaps == 4 for x in parsed)
    first = f.unpack12(parsed[0].packed, 16)
    assert list(first) == _golden_levels(0)  # frame 0 is the first sample, unfiltered
    for x in parsed:
        values = f.unpack12(x.packed, 16)
        assert values.min() >= 0 and values.max() <= 4095


def test_live_refused_rate_and_stop():
    (err,) = _replies("live_bad_rate")
    assert err.type == f.Reply.ERROR and f.Error.parse(err.payload).code == f.ErrorCode.BAD_ARGS
    (ok,) = _replies("live_stop")
    assert f.LiveOk.parse(ok.payload).rate == 0


def test_pack12_round_trip_and_odd_counts():
    for values in ([0, 4095, 1, 2048, 7], [4095], list(range(0, 4096, 257))):
        assert list(f.unpack12(f.pack12(values), len(values))) == values
    assert len(f.pack12(range(16))) + 3 == f.live_payload_size(16)
    assert f.live_packet_size(16) == 37
