"""What damage in a dump cost: byte ranges, pages, flights and frames (docs/HOST.md
"Damaged dumps"). Reads only; `ledl verify`, `ledl info DUMP` and `ledl convert` use it.

A damaged stretch costs nothing when everything it seems to have held is intact
elsewhere: another copy of the same page (a re-read, a later download), a page salvaged
from the stretch itself (its own commit CRC holds), a later configuration-area record,
or it is bytes after the last record with no record in them (garbage appended). Anything
else counts as lost: the pages it named with no intact copy, a stretch whose content
cannot be told at all, and a file that ends inside a record (cut short: whatever
followed is gone; a download appends after it and fetches again what the logger has).
A file cut exactly at a record boundary cannot be told from a shorter download.
"""
import dataclasses

from .. import formats as f
from .decode import LOST, decode_pages
from .dump import read_dump



@dataclasses.dataclass
class Stretch:
    """One damaged byte range of the dump, assessed."""

    start: int
    end: int
    pages: list  # seqs it named (unverified claims)
    lost_pages: list  # of those, seqs with no intact copy anywhere
    salvaged: int  # pages recovered from inside it
    config_lost: bool = False  # held a configuration-area record, none intact elsewhere
    unknown: bool = False  # content cannot be told: counted as lost
    garbage: bool = False  # after the last record, no record in it: nothing lost
    cut_short: bool = False  # the file ends inside a record: records after it are gone
    frames: list = dataclasses.field(default_factory=list)  # (flight, first, count)
    flights: list = dataclasses.field(default_factory=list)  # flights it touched
    cut_from: list = dataclasses.field(default_factory=list)  # cut short: (flight, first
    # frame missing) of the flights that went on past the end of the file
    cut_frames: list = dataclasses.field(default_factory=list)  # (flight, frames, file):
    # frames a ledl flight file beside the dump holds that this dump no longer gives

    @property
    def lost(self):
        return bool(self.lost_pages or self.config_lost or self.unknown or self.cut_short)

    def line(self):
        where = f"bytes {self.start}-{self.end - 1} ({self.end - self.start} B)"
        held = f"page(s) seq {seq_ranges(self.pages)}" if self.pages else ""
        if self.salvaged:
            held += f"{', ' if held else ''}{self.salvaged} salvaged"
        if self.garbage:
            return f"damaged: {where}: no record in it (garbage after the last record); " \
                   f"nothing lost"
        if self.unknown and not self.pages:
            pages = -(-(self.end - self.start) // (f.PAGE_SIZE + f.RECORD_OVERHEAD))
            return f"damaged: {where}: no recognisable record; up to {pages} page(s) " \
                   f"unaccounted for (LOST)"
        if not self.lost:
            return f"damaged: {where}: {held or 'a record'}; nothing lost (intact copies)"
        cost = [f"seq {seq_ranges(self.lost_pages)}"] if self.lost_pages else []
        if self.config_lost:
            cost.append("the configuration area")
        if self.unknown:
            cost.append("records that left no trace")
        if self.cut_short:
            cost.append("the file ends inside a record (cut short): " + self._cut_text())
        cost += [f"flight {fl} frames {a}-{a + n - 1}" for fl, a, n in self.frames
                 if a is not None]  # (a None: counted in the cut text)
        return f"damaged: {where}: {held or 'a record'}; LOST {', '.join(cost)}"


    def _cut_text(self):
        """What a truncation cost: the flights from where the file ends, counted
        against the flight files converted earlier when there are any."""
        counted = {fl: (n, name) for fl, n, name in self.cut_frames}
        parts = []
        for fl, first in self.cut_from:
            n, name = counted.pop(fl, (None, None))
            held = f" ({n} frames: {name} beside the dump holds them)" if n else ""
            parts.append(f"flight {fl} from frame {first} on{held}")
        parts += [f"flight {fl}: {n} frames ({name} beside the dump holds them)"
                  for fl, (n, name) in counted.items()]
        return ", ".join(parts + ["any records after it"])


@dataclasses.dataclass
class DumpCheck:
    path: object
    logger_id: int
    records: int
    salvaged: int
    size: int
    header_problem: str
    stretches: list
    frames_lost: int  # frames of known flights lost to the damage

    @property
    def damaged(self):
        return bool(self.stretches or self.header_problem)

    @property
    def lost(self):
        empty = bool(self.header_problem) and not self.records  # nothing left to read
        return empty or any(s.lost for s in self.stretches)

    def lines(self):
        out = []
        if self.header_problem:
            cost = "no intact record left (LOST)" if not self.records else "nothing lost"
            out.append(f"damaged: {self.header_problem}; {cost}")
        out += [s.line() for s in self.stretches]
        return out

    def summary(self):
        if not self.damaged:
            return f"dump intact: {self.records} records, {self.size} bytes"
        lost = [s for s in self.stretches if s.lost]
        pages = sorted({p for s in lost for p in s.lost_pages})
        flights = sorted({fl for s in lost for fl, _a, _n in s.frames})
        if not lost and self.lost:
            return "dump damaged, DATA LOST: no intact record left"
        if not lost:
            return (f"dump damaged, nothing lost: {len(self.stretches)} damaged stretch(es)"
                    f", {self.salvaged} page(s) salvaged")
        return (f"dump damaged, DATA LOST: {len(lost)} stretch(es), "
                f"{sum(s.end - s.start for s in lost)} bytes; {len(pages)} page(s)"
                f" ({'at least ' if any(s.cut_short for s in lost) else ''}"
                f"{self.frames_lost} frames of flight(s) {seq_ranges(flights) or '-'}) with "
                f"no intact copy" + ("; some content unknown" if any(s.unknown for s in lost)
                                     else ""))


def seq_ranges(numbers):
    """'3-7, 9, 12-13' for page seqs, flight numbers or any whole numbers."""
    out, xs, i = [], sorted(set(numbers)), 0
    while i < len(xs):
        j = i
        while j + 1 < len(xs) and xs[j + 1] == xs[j] + 1:
            j += 1
        out.append(f"{xs[i]}" if i == j else f"{xs[i]}-{xs[j]}")
        i = j + 1
    return ", ".join(out)


def _frames_of(claim, flights, starts):
    """[(flight, first, count)] of the lost gaps where the claimed page's frames were:
    from its first frame up to the next page of the flight in the dump."""
    flight = flights.get(claim.flight)
    if flight is None:
        return []
    later = [s for s in starts.get(claim.flight, ()) if s > claim.first_frame]
    end = min(later, default=flight.n_frames)
    return [(claim.flight, g.start_frame, g.frames) for g in flight.gaps
            if g.cause == LOST and g.start_frame < end
            and g.start_frame + g.frames > claim.first_frame]


def assess(dump, flights):
    """A DumpCheck of `dump` (store.dump.Dump) given its decoded flights."""
    partial = {c.seq for d in dump.damage for c in d.claims
               if c.seq is not None and not c.salvaged}
    best = dump.best_pages()
    # intact elsewhere: a verified copy that is not a partial salvage from a stretch
    valid = {info.seq for info, rec in best if info.valid
             and not (rec.salvaged and info.seq in partial)}
    starts = {}
    for info, _rec in best:
        if info.valid and info.kind == f.PageKind.DATA:
            starts.setdefault(info.flight, []).append(info.first_frame)
    by_number = {fl.number: fl for fl in flights}
    stretches = []
    for d in dump.damage:
        page_claims = [c for c in d.claims if c.seq is not None]
        named = {c.address for c in page_claims}
        stretch = Stretch(d.start, d.end, sorted({c.seq for c in page_claims}), [],
                          sum(c.salvaged for c in page_claims))
        stretch.lost_pages = sorted({c.seq for c in page_claims
                                     if not c.salvaged and c.seq not in valid})
        later = {r.address for r in dump.records if r.offset > d.start and not r.salvaged}
        for c in d.claims:
            if c.seq is None and c.address not in named:
                if c.address == 0:
                    stretch.config_lost |= 0 not in later
                elif c.address not in later:
                    stretch.unknown = True  # a page record of unknown seq, no newer copy
        frames = {x for c in page_claims if c.seq in stretch.lost_pages
                  for x in _frames_of(c, by_number, starts)}
        stretch.frames = sorted(frames)
        stretch.flights = sorted({c.flight for c in page_claims})
        stretch.cut_short = d.cut_short
        if d.cut_short:
            stretch.cut_from = sorted({(c.flight, c.first_frame) for c in page_claims
                                       if not c.salvaged and c.flight is not None})
        if not d.claims:
            stretch.garbage = d.at_end and not d.has_magic
            stretch.unknown = not stretch.garbage
        elif d.unexplained:
            stretch.unknown = True  # room for records that left no trace
        stretches.append(stretch)
    cut = next((s for s in stretches if s.cut_short), None)
    if cut is not None:
        cut.cut_frames = _held_beside(dump, by_number, min((fl for fl, _a in cut.cut_from),
                                                           default=max(by_number, default=0)))
        cut.frames = sorted(set(cut.frames) | {(fl, None, n) for fl, n, _f in cut.cut_frames})
    lost_gaps = {x for s in stretches for x in s.frames}
    return DumpCheck(path=dump.path, logger_id=dump.logger_id, records=len(dump.records),
                     salvaged=sum(r.salvaged for r in dump.records), size=dump.size,
                     header_problem=dump.header_problem, stretches=stretches,
                     frames_lost=sum(n for _fl, _a, n in lost_gaps))


def _held_beside(dump, flights, first):
    """[(flight, frames, file name)]: frames of data that ledl's flight files beside the
    dump (flight `first` and later ones) hold and the dump's flights no longer give."""
    from .carry import data_frames, read_old

    out = []
    for path in sorted(dump.path.parent.glob("flight-*.h5")):
        old = read_old(path)
        if old is None or not old.made_by_ledl or old.logger_id != dump.logger_id \
                or old.flight is None or old.flight < first:
            continue
        now = data_frames(flights[old.flight]) if old.flight in flights else 0
        if old.data_frames > now:
            out.append((old.flight, old.data_frames - now, path.name))
    return out


def load(path):
    """(Dump, flights, damaged pages) of a dump file: everything `info` and convert need."""
    dump = read_dump(path)
    pages = [info for info, _rec in dump.best_pages()]
    flights, damaged = decode_pages(pages)
    return dump, flights, damaged


def check(path):
    """Read the dump at `path` end to end and assess its damage; writes nothing."""
    dump, flights, _damaged = load(path)
    return assess(dump, flights)
