"""The firmware's golden protocol exchanges (tests/golden/exchanges.json), read by the
host's receiver and payload declarations: both ends agree on every byte of PROTOCOL.md."""
import json
from pathlib import Path

import pytest

from ledl import formats as f
from ledl.link.framing import Receiver, encode_packet

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "exchanges.json"
EXCHANGES = {x["name"]: x for x in json.loads(GOLDEN.read_text())}
LOGGER_ID = 0x4C450007  # tests/firmware/make_golden.py


def _replies(name):
    rx = Receiver()
    for hexpkt in EXCHANGES[name]["replies"]:
        rx.feed(bytes.fromhex(hexpkt))
    out = []
    while (p := rx.next_packet()) is not None:
        out.append(p)
    assert len(out) == len(EXCHANGES[name]["replies"]), "every golden reply is one packet"
    return out


@pytest.mark.parametrize("name", sorted(EXCHANGES))
def test_host_frames_requests_exactly_as_the_firmware_expects(name):
    req = bytes.fromhex(EXCHANGES[name]["request"])
    ptype, seq, length = req[2], req[3], int.from_bytes(req[4:6], "little")
    assert encode_packet(ptype, seq, req[6:6 + length]) == req
    assert all(p.seq == seq for p in _replies(name))


def test_identity():
    (p,) = _replies("identify")
    ident = f.Identity.parse(p.payload)
    assert p.type == f.Reply.IDENTITY
    assert (ident.logger_id, ident.page_size, ident.ring_pages, ident.memory_size) == \
        (LOGGER_ID, 2048, 255, 524288)


def test_status_and_flights():
    (s,) = _replies("status")
    status = f.Status.parse(s.payload)
    assert status.n_flights == 2 and status.pages_used == 5 and status.clock_set
    (fl,) = _replies("list_flights")
    flights = f.Flights.parse(fl.payload)
    assert [(e.flight, e.first_seq, e.last_seq, e.frames) for e in flights] == \
        [(1, 0, 2, 80), (2, 3, 4, 40)]
    assert flights[0].flags.ended and flights[1].flags.ended  # make_golden stops flight 2


def test_read_streams():
    got = _replies("read_pages")
    data = [f.PageData.parse(p.payload) for p in got if p.type == f.Reply.PAGE_DATA]
    assert [(d.seq, d.offset, len(d.data)) for d in data] == \
        [(1, 0, 1024), (1, 1024, 1024), (2, 0, 1024), (2, 1024, 1024)]
    done = f.ReadDone.parse(got[-1].payload)
    assert got[-1].type == f.Reply.READ_DONE and (done.packets, done.pages_missing) == (4, 0)
    missing = _replies("read_pages_missing")
    assert missing[0].type == f.Reply.NO_PAGE and f.NoPage.parse(missing[0].payload).seq == 200
    mem = [f.MemoryData.parse(p.payload) for p in _replies("read_memory")[:-1]]
    assert [(m.address, len(m.data)) for m in mem] == [(0, 32), (32, 32)]


def test_config_token_and_errors():
    (cfg,) = _replies("get_config")
    config = json.loads(cfg.payload)
    assert config["logger_id"] == LOGGER_ID and len(config["channels"]) == 16
    (tok,) = _replies("erase_token")
    assert tok.type == f.Reply.TOKEN and f.Token.parse(tok.payload).token & 1
    for name, code in (("erase_bad_token", f.ErrorCode.BAD_TOKEN),
                       ("unknown", f.ErrorCode.UNKNOWN), ("bad_args", f.ErrorCode.BAD_ARGS)):
        (err,) = _replies(name)
        assert err.type == f.Reply.ERROR and f.Error.parse(err.payload).code == code
    (pong,) = _replies("ping")
    assert pong.payload == b"light eagle"
