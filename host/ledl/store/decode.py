"""Pages -> flights (docs/FORMAT.md), vectorised with numpy.

Each flight becomes one int16 array (frames x channels) starting at `start_frame`;
frames that are not there hold FILL_VALUE (-32768) and are listed in `gaps` with a
cause: "not sampled" (the logger wrote a GAP event) or "lost" (the page is missing,
damaged or overwritten).
"""
import dataclasses
import datetime as dt
from collections import defaultdict

import numpy as np

from .. import formats as f
from .arice import ENC_ARICE, decode_many
from .codec import ENC_RICE, decode_cached
from ..errors import FormatError
from .pages import PageStatus, header_json

DEFAULT_RATE_HZ = 20  # FORMAT.md sampling; used only when the header page is lost
NOT_SAMPLED = "not sampled"
LOST = "lost"
_COVERED, _LOST, _NOT_SAMPLED = 0, 1, 2
_CAUSES = {_LOST: LOST, _NOT_SAMPLED: NOT_SAMPLED}


@dataclasses.dataclass(frozen=True)
class Gap:
    start_frame: int
    frames: int
    cause: str


@dataclasses.dataclass(frozen=True)
class Mark:
    frame: int
    source: int  # formats.MarkSource
    number: int


@dataclasses.dataclass
class DamagedPage:
    seq: int  # as claimed by the page's (unverified) header
    flight: int
    first_frame: int
    problem: str
    cost: Gap = None  # the frames of `flight` this page took with it, when known


@dataclasses.dataclass
class Flight:
    number: int
    header: dict  # the header page JSON, None when the header page is lost
    channels: list  # channel-table entries (dicts with name, input, axis, desc)
    rate_hz: float
    start_frame: int  # frame index of samples[0]
    samples: np.ndarray  # int16, (frames, channels)
    gaps: list
    marks: list
    ended: bool  # an END event was found
    seqs: list  # valid pages used, header included
    damaged: list = dataclasses.field(default_factory=list)
    problems: list = dataclasses.field(default_factory=list)

    @property
    def header_lost(self):
        return self.header is None

    @property
    def n_frames(self):
        """One past the last frame index."""
        return self.start_frame + len(self.samples)

    @property
    def start_time(self):
        return (self.header or {}).get("start_time")

    @property
    def duration_s(self):
        return self.n_frames / self.rate_hz

    def frame_index(self):
        return np.arange(self.start_frame, self.n_frames, dtype=np.int64)

    def times(self):
        """Seconds since the flight's frame 0, one per row of `samples`."""
        return self.frame_index() / float(self.rate_hz)

    def lost_frames(self):
        return sum(g.frames for g in self.gaps)


def iso_time(unix_s):
    """ISO 8601 UTC text of a Unix time, e.g. 2025-12-13T04:26:40.250000Z."""
    return dt.datetime.fromtimestamp(unix_s, dt.timezone.utc).isoformat().replace("+00:00", "Z")


def default_channels(n_channels):
    return [dict(name=f"ch{i:02d}", input=i, axis=None, desc="") for i in range(n_channels)]


def _header_of(pages, problems):
    for page in pages:
        if page.kind == f.PageKind.HEADER:
            try:
                return header_json(page)
            except FormatError as exc:
                problems.append(str(exc))
    return None


def _channels_of(header, data_pages):
    channels = header.get("channels") if header else None
    if isinstance(channels, list) and all(isinstance(ch, dict) for ch in channels):
        return [dict(ch) for ch in channels]
    counts = [p.n_channels for p in data_pages]
    return default_channels(max(set(counts), key=counts.count) if counts else 0)


def decode_streams(pages):
    """Frames of every valid encoding-3 data page, decoded together (arice.decode_many:
    one numpy step per sample position, all pages at once): {id(page): array or
    FormatError}."""
    by_nch = defaultdict(list)
    for page in pages:
        if page.valid and page.kind == f.PageKind.DATA and page.encoding == ENC_ARICE:
            by_nch[page.n_channels].append(page)
    out = {}
    for nch, group in by_nch.items():
        got = decode_many([(p.payload, p.payload_bits, p.n_frames) for p in group], nch)
        out.update((id(p), g) for p, g in zip(group, got))
    return out


def _fill(samples, start_frame, pages, streams, problems):
    """Copy every page's frames into `samples`; the cause array marks what was covered."""
    cause = np.full(len(samples), _LOST, dtype=np.uint8)
    n_ch = samples.shape[1]
    for page in pages:
        if page.encoding == ENC_ARICE:
            block = streams[id(page)]
            if isinstance(block, FormatError):
                problems.append(f"page {page.seq}: {block}")
                continue
        elif page.encoding == ENC_RICE:
            block = decode_cached(page.payload, page.n_frames, n_ch)
        else:
            block = np.frombuffer(page.payload, dtype="<i2").reshape(page.n_frames, n_ch)
        lo = page.first_frame - start_frame
        samples[lo : lo + page.n_frames] = block
        cause[lo : lo + page.n_frames] = _COVERED
    return cause


def _mark_not_sampled(cause, start_frame, gap_events):
    for ev in gap_events:
        lo = max(ev.frame - start_frame, 0)
        if ev.value == 0xFFFF:  # saturated: the gap runs to the next covered frame
            covered = np.flatnonzero(cause[lo:] == _COVERED)
            hi = lo + (covered[0] if len(covered) else len(cause) - lo)
        else:
            hi = ev.frame + ev.value - start_frame
        span = cause[lo:hi]
        span[span == _LOST] = _NOT_SAMPLED


def _runs(cause, start_frame):
    """Gaps from the per-frame cause array: runs of equal non-covered values."""
    if not len(cause):
        return []
    edges = np.flatnonzero(np.diff(cause)) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges, [len(cause)]))
    return [
        Gap(int(s) + start_frame, int(e - s), _CAUSES[int(cause[s])])
        for s, e in zip(starts, ends)
        if cause[s] != _COVERED
    ]


def _usable(page, n_ch, problems):
    if page.encoding not in (f.Encoding.PLAIN, ENC_RICE, ENC_ARICE):
        problems.append(f"page {page.seq}: encoding {page.encoding} not supported")
        return False
    if page.n_channels != n_ch:
        problems.append(f"page {page.seq}: {page.n_channels} channels, flight has {n_ch}")
        return False
    return True


def decode_flight(number, pages, streams=None):
    """One Flight from its valid pages (any order). `streams`: decode_streams of them
    (or of more pages), when the caller has it already."""
    pages = sorted(pages, key=lambda p: p.seq)
    if streams is None:
        streams = decode_streams(pages)
    problems = []
    header = _header_of(pages, problems)
    data = [p for p in pages if p.kind == f.PageKind.DATA]
    channels = _channels_of(header, data)
    rate_hz = (header or {}).get("rate_hz") or DEFAULT_RATE_HZ
    n_ch = len(channels)
    usable = [p for p in data if _usable(p, n_ch, problems)]
    events = [e for p in data for e in p.events]
    ends = [e.frame for e in events if e.kind == f.EventKind.END]
    gap_events = [e for e in events if e.kind == f.EventKind.GAP]
    last = max(
        [p.first_frame + p.n_frames for p in usable]
        + ends
        + [e.frame + (e.value if e.value != 0xFFFF else 0) for e in gap_events],
        default=0,
    )
    if header is not None or not usable:
        start = 0
    else:
        start = min(p.first_frame for p in usable)
    samples = np.full((max(last - start, 0), n_ch), f.FILL_VALUE, dtype=np.int16)
    cause = _fill(samples, start, usable, streams, problems)
    _mark_not_sampled(cause, start, gap_events)
    gaps = _runs(cause, start)
    if start > 0:
        gaps.insert(0, Gap(0, start, LOST))  # overwritten by the ring before the download
    marks = [Mark(e.frame, e.source, e.value) for e in events if e.kind == f.EventKind.MARK]
    return Flight(
        number=number, header=header, channels=channels, rate_hz=rate_hz,
        start_frame=start, samples=samples, gaps=gaps, marks=marks, ended=bool(ends),
        seqs=[p.seq for p in pages], problems=problems,
    )


def _damage_cost(page, flights):
    flight = flights.get(page.flight)
    if flight is None:
        return None
    for gap in flight.gaps:
        if gap.cause == LOST and gap.start_frame <= page.first_frame < gap.start_frame + gap.frames:
            return gap
    return None


def decode_pages(pages):
    """Flights (by number, oldest first) and damaged pages from checked pages.

    Returns (flights: list[Flight], damaged: list[DamagedPage]); each damaged page is
    also attached to the flight it claims to belong to, with the frames it cost.
    """
    by_flight = defaultdict(list)
    damaged_pages = []
    for page in pages:
        if page.status is PageStatus.VALID:
            by_flight[page.flight].append(page)
        elif page.status is PageStatus.DAMAGED:
            damaged_pages.append(page)
    oldest_first = sorted(by_flight.items(), key=lambda item: min(p.seq for p in item[1]))
    streams = decode_streams([p for _n, ps in oldest_first for p in ps])
    flights = {n: decode_flight(n, ps, streams) for n, ps in oldest_first}
    damaged = []
    for page in sorted(damaged_pages, key=lambda p: p.seq):
        entry = DamagedPage(page.seq, page.flight, page.first_frame, page.problem,
                            _damage_cost(page, flights))
        damaged.append(entry)
        if page.flight in flights:
            flights[page.flight].damaged.append(entry)
    return list(flights.values()), damaged
