"""Pages -> flights: samples, gaps (GAP events and missing pages), marks, END, damage."""
import numpy as np

import pagebuilder as pb
from ledl.store.decode import LOST, NOT_SAMPLED, Gap, decode_pages
from ledl.store.pages import check_page


def decode(pages):
    return decode_pages([check_page(raw) for _seq, raw in pages])


def test_two_flights(pages):
    flights, damaged = decode(pages)
    assert [fl.number for fl in flights] == [1, 2] and damaged == []
    one, two = flights
    assert one.samples.shape == (150, 16) and one.samples.dtype == np.int16
    assert (one.samples == pb.ramp(150)).all()
    assert one.gaps == [] and one.ended
    assert [(m.frame, m.number, m.source) for m in one.marks] == [(12, 1, 2), (100, 2, 2)]
    assert one.header["flight"] == 1 and one.channels[0]["name"] == "c0"
    assert one.start_time == 1765600000.25 and one.rate_hz == 20
    assert not two.ended


def test_gap_event_fills_and_reports():
    fl = decode(pb.flight_pages(2, 1, 130, gap=(70, 5)))[0][0]
    assert fl.gaps == [Gap(70, 5, NOT_SAMPLED)]
    assert (fl.samples[70:75] == -32768).all()
    expected = pb.ramp(135)
    keep = np.r_[0:70, 75:135]
    assert (fl.samples[keep] == expected[keep]).all()
    assert np.allclose(fl.times()[:3], [0, 0.05, 0.1])


def test_missing_page_is_a_lost_gap():
    pages = pb.flight_pages(2, 1, 180)
    del pages[2]  # frames 60..119
    fl = decode(pages)[0][0]
    assert fl.gaps == [Gap(60, 60, LOST)]
    assert fl.n_frames == 180 and fl.lost_frames() == 60


def test_saturated_gap_runs_to_next_page():
    """A GAP value saturates at 65535: the next page's first_frame gives the real length."""
    header = pb.flight_pages(2, 1, 0, end=False)[0]
    before = pb.build_page(2, 2, samples=pb.ramp(30), events=[(30, pb.GAP, 0, 65535)])
    after = pb.build_page(3, 2, first_frame=70030, samples=pb.ramp(10, 16, 70030))
    fl = decode([header, (2, before), (3, after)])[0][0]
    assert fl.gaps == [Gap(30, 70000, NOT_SAMPLED)] and fl.n_frames == 70040


def test_lost_header_names_channels_and_starts_at_first_page():
    pages = pb.flight_pages(4, 1, 200)[2:]  # header and frames 0..59 overwritten
    fl = decode(pages)[0][0]
    assert fl.header_lost and [c["name"] for c in fl.channels][:2] == ["ch00", "ch01"]
    assert fl.start_frame == 60 and len(fl.samples) == 140
    assert fl.gaps == [Gap(0, 60, LOST)]
    assert np.allclose(fl.times()[0], 3.0)


def test_damaged_page_reports_the_frames_it_cost():
    pages = pb.flight_pages(5, 1, 180)
    seq, raw = pages[2]
    torn = bytearray(raw)
    torn[24 + 11] ^= 0xFF  # its only commit slot
    pages[2] = (seq, bytes(torn))
    flights, damaged = decode(pages)
    assert len(damaged) == 1 and damaged[0].seq == seq and damaged[0].flight == 5
    assert damaged[0].cost == Gap(60, 60, LOST)
    assert flights[0].damaged == damaged


def test_empty_flight_header_only():
    fl = decode(pb.flight_pages(6, 1, 0, end=False)[:1])[0][0]
    assert fl.samples.shape == (0, 16) and fl.gaps == [] and not fl.ended


def test_unsupported_encoding_is_reported_not_decoded():
    pages = pb.flight_pages(7, 1, 60)
    seq, _ = pages[1]
    pages[1] = (seq, pb.build_page(seq, 7, samples=pb.ramp(60), encoding=9,
                                   events=[(60, pb.END, 0, 0)]))
    fl = decode(pages)[0][0]
    assert fl.gaps == [Gap(0, 60, LOST)] and "encoding 9" in fl.problems[0]
