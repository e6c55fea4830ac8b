"""The host's append-only dump file (docs/FORMAT.md "The host's dump file").

Every record is flushed and fsync'd as it is appended, so a download cut at any
moment keeps everything verified so far. Damage anywhere costs only the records it
touches: a record whose CRC fails is skipped by searching for the next one whose magic
and CRC hold (resynchronisation), and inside a damaged stretch any page whose own
commit CRC still holds is salvaged. A damaged 16-byte file header is recovered from
the file and folder names and from the pages. The writer never truncates, rewrites or
drops anything there: it appends after whatever the file ends with.
"""
import collections
import contextlib
import dataclasses
import os
import re
from pathlib import Path

import construct as c

from .. import formats as f
from ..errors import DiskFullError, DumpError
from . import guard
from .pages import PageStatus, check_config_area, check_page, slots_intact

_record_header = f.RecordHeader.compile()
_CRC_SIZE = f.RECORD_CRC_SIZE
MAX_RECORD = f.MEMORY_SIZE  # no record holds more than the logger's memory
_NAME = re.compile(r"logger-(\d+)\.dump$")


def logger_dir(out_dir, logger_id):
    """Where everything of one logger goes: OUT/<logger-id>/ (decimal id)."""
    return Path(out_dir) / str(logger_id)


def dump_path(out_dir, logger_id):
    return logger_dir(out_dir, logger_id) / f"logger-{logger_id}.dump"


@dataclasses.dataclass(frozen=True)
class Record:
    address: int
    status: int  # formats.RecordStatus
    data: bytes
    offset: int  # where the record starts in the file
    index: int  # order of appearance: later records are newer
    salvaged: bool = False  # found inside a damaged stretch, its page's CRC holds


@dataclasses.dataclass(frozen=True)
class Claim:
    """What a damaged stretch seems to have held (unverified)."""

    address: int
    seq: int = None  # from a page header found in it, else None
    flight: int = None
    first_frame: int = None
    salvaged: bool = False  # the page's own CRC held: nothing of it is lost


@dataclasses.dataclass(frozen=True)
class Damage:
    """Bytes [start, end) of the file that are not intact records."""

    start: int
    end: int
    claims: tuple = ()
    at_end: bool = False  # runs to the end of the file
    has_magic: bool = False  # holds a record or page magic
    unexplained: int = 0  # bytes no claimed record accounts for (room for lost records)
    cut_short: bool = False  # the file ends inside a record: whatever followed is gone

    @property
    def size(self):
        return self.end - self.start


@dataclasses.dataclass
class Dump:
    """Everything readable in a dump file."""

    path: Path
    logger_id: int
    page_size: int
    records: list
    good_size: int  # end of the last intact record
    damage: list = dataclasses.field(default_factory=list)  # Damage stretches
    header_problem: str = ""  # the 16-byte file header was damaged (and recovered)
    size: int = 0  # bytes in the file

    @property
    def torn(self):
        """One line about the damage, "" if the file is intact."""
        parts = [self.header_problem] if self.header_problem else []
        if self.damage:
            spans = ", ".join(f"{d.start}-{d.end - 1}" for d in self.damage[:4])
            more = f" and {len(self.damage) - 4} more" if len(self.damage) > 4 else ""
            parts.append(f"{sum(d.size for d in self.damage)} damaged byte(s) at "
                         f"{spans}{more} skipped")
        return "; ".join(parts)

    def page_records(self):
        return [r for r in self.records if r.status != f.RecordStatus.RAW]

    def best_pages(self):
        """[(PageInfo, Record)]: the best copy of every ring page in the dump, by seq.

        Same page (address and seq) in several records: a verified copy beats a damaged
        one, then the one covering most frames (and events) wins, then the newest.
        """
        best = {}
        for rec in self.page_records():
            if len(rec.data) != f.PAGE_SIZE:
                continue
            info = check_page(rec.data)
            if info.status is PageStatus.EMPTY or f.page_address(info.seq) != rec.address:
                # A damaged header whose seq does not fit its address: key by address.
                key = ("address", rec.address, rec.index)
            else:
                key = info.seq
            rank = (info.valid, info.n_frames, len(info.events), len(info.payload), rec.index)
            if key not in best or rank > best[key][2]:
                best[key] = (info, rec, rank)
        chosen = [(info, rec) for info, rec, _ in best.values()]
        return sorted(chosen, key=lambda pair: (pair[0].seq, pair[1].index))

    def config(self):
        """The logger configuration from the newest raw config-area record, or None."""
        for rec in reversed(self.records):
            if rec.status == f.RecordStatus.RAW and rec.address == 0:
                return check_config_area(rec.data)
        return None

    def memory_image(self):
        """address -> bytes: newest record per address (for the Intel HEX image)."""
        image = {}
        for rec in self.records:
            image[rec.address] = rec.data
        return image


# --- reading -------------------------------------------------------------------------


def _record_at(blob, pos):
    """(address, status, data start, end) of an intact record at `pos`, else None."""
    end = pos + f.RECORD_HEADER_SIZE
    if end > len(blob) or blob[pos : pos + 4] != f.RECORD_MAGIC:
        return None
    try:
        h = _record_header.parse(blob[pos:end])
    except c.ConstructError:
        return None
    data_end = end + h.length
    if h.length > MAX_RECORD or data_end + _CRC_SIZE > len(blob):
        return None
    crc = int.from_bytes(blob[data_end : data_end + _CRC_SIZE], "little")
    if f.crc32(blob[pos:data_end]) != crc:
        return None
    return h.address, h.status, end, data_end + _CRC_SIZE


def _scan(blob, start):
    """(intact records as (offset, address, status, data), [(start, end)] damaged)."""
    records, damaged, pos, bad_from = [], [], start, None
    while pos < len(blob):
        found = _record_at(blob, pos)
        if found is not None:
            if bad_from is not None:
                damaged.append((bad_from, pos))
                bad_from = None
            address, status, data_start, end = found
            records.append((pos, address, status, blob[data_start : end - _CRC_SIZE]))
            pos = end
            continue
        if bad_from is None:
            bad_from = pos
        nxt = blob.find(f.RECORD_MAGIC, pos + 1)
        pos = len(blob) if nxt < 0 else nxt
    if bad_from is not None:
        damaged.append((bad_from, len(blob)))
    return records, damaged


def _positions(blob, magic, start, end):
    out, pos = [], blob.find(magic, start, end)
    while pos >= 0:
        out.append(pos)
        pos = blob.find(magic, pos + 1, end)
    return out


_PAGE_RECORD = f.RECORD_HEADER_SIZE + f.PAGE_SIZE + _CRC_SIZE


def _unexplained(start, end, extents, blob):
    """Bytes of [start, end) outside every claimed record's extent; a tail at the end
    of the file with no magic in it (garbage appended) does not count."""
    covered, pos, free = sorted(extents), start, []
    for a, b in covered:
        if a > pos:
            free.append((pos, min(a, end)))
        pos = max(pos, b)
    if pos < end:
        free.append((pos, end))
    if free and free[-1][1] == len(blob) and \
            blob.find(f.RECORD_MAGIC, *free[-1]) < 0 and blob.find(f.PAGE_MAGIC, *free[-1]) < 0:
        free.pop()
    return sum(b - a for a, b in free if b - a >= f.RECORD_HEADER_SIZE + _CRC_SIZE)


def _examine(blob, start, end):
    """Claims on what a damaged stretch held, pages salvaged from it, and the bytes no
    claim accounts for."""
    claims, salvaged, extents = {}, [], []
    for pos in _positions(blob, f.RECORD_MAGIC, start, end):
        head = blob[pos : pos + f.RECORD_HEADER_SIZE]
        if len(head) == f.RECORD_HEADER_SIZE:
            fields = _record_header.parse(head)  # a damaged one too: only the magic is checked
            address, length = fields.address, fields.length
            if address < f.MEMORY_SIZE and address % f.PAGE_SIZE == 0:
                claims.setdefault(pos + f.RECORD_HEADER_SIZE, Claim(address))
                size = length + f.RECORD_OVERHEAD if length <= MAX_RECORD else _PAGE_RECORD
                extents.append((pos, pos + size))
    for pos in _positions(blob, f.PAGE_MAGIC, start, end):
        raw = blob[pos : pos + f.PAGE_SIZE]
        raw = raw + bytes(f.PAGE_SIZE - len(raw))
        info = check_page(raw)
        address = f.page_address(info.seq)
        if not f.RING_FIRST * f.PAGE_SIZE <= address < f.MEMORY_SIZE:
            continue  # not a page header: a damaged one, or data that looks like it
        extents.append((pos - f.RECORD_HEADER_SIZE, pos - f.RECORD_HEADER_SIZE + _PAGE_RECORD))
        if info.valid:
            salvaged.append((pos, address, raw))
        # salvaged whole only when no commit slot was damaged (else it may have held more)
        claims[pos] = Claim(address, info.seq, info.flight, info.first_frame,
                            info.valid and slots_intact(raw))
    cut = end == len(blob) and any(b > len(blob) for _a, b in extents)
    return tuple(claims[k] for k in sorted(claims)), salvaged, \
        _unexplained(start, end, extents, blob), cut


def _name_id(path):
    m = _NAME.search(path.name)
    if m:
        return int(m.group(1))
    return int(path.parent.name) if path.parent.name.isdigit() else None


def _header(blob, path):
    """(logger_id or None, problem) from the 16-byte file header."""
    if len(blob) < f.DUMP_HEADER_SIZE:
        return None, f"file header torn (file is {len(blob)} bytes)"
    try:
        h = f.DumpHeader.parse(blob[: f.DUMP_HEADER_SIZE])
    except c.ConstructError:
        return None, "file header damaged (no LEDLDUMP magic)"
    if h.version != f.DUMP_VERSION or h.page_size != f.PAGE_SIZE:
        return h.logger_id, (f"file header damaged or of another ledl (version {h.version},"
                             f" page size {h.page_size})")
    return h.logger_id, ""


def _page_ids(records):
    ids = collections.Counter()
    for rec in records:
        if rec.status != f.RecordStatus.RAW and len(rec.data) == f.PAGE_SIZE:
            info = check_page(rec.data)
            if info.valid:
                ids[info.logger_id] += 1
    return ids


def _logger_id(path, header_id, problem, records):
    """The logger id, and the header problem (amended when the id field was damaged)."""
    named, pages = _name_id(path), _page_ids(records)
    from_pages = pages.most_common(1)[0][0] if pages else None
    if not problem:
        if named is not None and header_id != named and from_pages == named:
            return named, f"file header damaged (logger id {header_id}, its name and " \
                          f"pages say {named})"
        return header_id, ""
    for candidate, source in ((named, "its name"), (from_pages, "its pages"),
                              (header_id, "the damaged header")):
        if candidate is not None:
            return candidate, f"{problem}; logger {candidate} from {source}"
    raise DumpError(f"{path}: not a ledl dump (no LEDLDUMP magic, no intact record)")


def read_dump(path):
    """Read a dump file; damage is reported in `Dump.damage`/`header_problem`, not
    raised (DumpError only for a file that is not a dump or cannot be read)."""
    path = guard.regular_input(path, "dump", DumpError)
    try:
        blob = path.read_bytes()
    except OSError as exc:
        raise DumpError(f"{path}: cannot read ({exc.strerror})") from None
    header_id, problem = _header(blob, path)
    if problem and header_id is not None and "version" in problem and \
            blob.find(f.RECORD_MAGIC, f.DUMP_HEADER_SIZE) < 0:
        raise DumpError(f"{path}: {problem}; this ledl reads version {f.DUMP_VERSION}")
    start = 0 if problem else f.DUMP_HEADER_SIZE
    found, spans = _scan(blob, start)
    if problem and spans and spans[0][0] == 0:  # the header itself: reported as such
        first = (min(f.DUMP_HEADER_SIZE, spans[0][1]), spans[0][1])
        spans = ([first] if first[1] > first[0] else []) + spans[1:]
    items = [(off, addr, st, data, False) for off, addr, st, data in found]
    damage = []
    for a, b in spans:
        claims, salvaged, unexplained, cut = _examine(blob, a, b)
        items += [(off, addr, f.RecordStatus.VERIFIED, raw, True) for off, addr, raw in salvaged]
        magic = blob.find(f.RECORD_MAGIC, a, b) >= 0 or blob.find(f.PAGE_MAGIC, a, b) >= 0
        damage.append(Damage(a, b, claims, b == len(blob), magic, unexplained, cut))
    items.sort(key=lambda item: item[0])
    records = [Record(addr, st, data, off, i, salv)
               for i, (off, addr, st, data, salv) in enumerate(items)]
    logger_id, problem = _logger_id(path, header_id, problem, records)
    good = max((off + f.RECORD_HEADER_SIZE + len(data) + _CRC_SIZE
                for off, _a, _s, data in found), default=min(len(blob), f.DUMP_HEADER_SIZE))
    return Dump(path, logger_id, f.PAGE_SIZE, records, good, damage, problem, len(blob))


# --- writing -------------------------------------------------------------------------


def encode_record(address, data, status):
    head = f.RecordHeader.build(dict(address=address, length=len(data), status=status))
    return head + data + f.crc32(head, data).to_bytes(4, "little")


class DumpWriter:
    """Appends records to a dump, creating it first if needed.

    An existing file is never cut, rewritten or reordered: new records go after its
    last byte, damaged or not (readers resynchronise on the next record's magic).
    `cut` says what damage the file had when it was opened ("" if none). A full disk is
    DiskFullError: the record that did not fit is taken back off, a new dump removed."""

    def __init__(self, path, logger_id):
        self.path = Path(path)
        self.cut = ""
        if self.path.exists() and self.path.stat().st_size > 0:
            dump = read_dump(self.path)
            if dump.logger_id != logger_id:
                raise DumpError(
                    f"{self.path}: dump of logger {dump.logger_id}, not {logger_id}"
                )
            self.cut = dump.torn
            self._file = open(self.path, "r+b", buffering=0)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            created = not self.path.exists()
            self._file = open(self.path, "r+b" if not created else "xb", buffering=0)
            header = dict(version=f.DUMP_VERSION, page_size=f.PAGE_SIZE, logger_id=logger_id)
            try:
                self._write(f.DumpHeader.build(header))
            except BaseException:
                self._file.close()
                if created:
                    self.path.unlink()  # ours, and empty: nothing to keep
                raise
            _fsync_dir(self.path.parent)

    def append(self, address, data, status):
        self._write(encode_record(address, bytes(data), status))

    def _write(self, blob):
        end, view = self._file.seek(0, os.SEEK_END), memoryview(blob)
        try:
            while view:  # unbuffered: a failed write leaves nothing to flush later
                view = view[self._file.write(view):]
            os.fsync(self._file.fileno())
        except OSError as exc:
            if not guard.disk_full(exc):
                raise
            with contextlib.suppress(OSError):  # only the bytes this write added
                os.ftruncate(self._file.fileno(), end)
            raise DiskFullError(f"{self.path}: no space left on the device (or over the file "
                                f"size limit); the dump keeps its {end} bytes, the record "
                                f"that did not fit was not added") from None

    def close(self):
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _fsync_dir(directory):
    # Makes the new file's directory entry durable too (POSIX); harmless elsewhere.
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
