"""The host's append-only dump file (docs/FORMAT.md "The host's dump file").

Every record is flushed and fsync'd as it is appended, so a download cut at any
moment keeps everything verified so far. A torn last record ends the readable part;
readers report it and use what comes before; a writer reopening the file cuts it off.
"""
import dataclasses
import os
from pathlib import Path

import construct as c

from .. import formats as f
from ..errors import DumpError
from .pages import PageStatus, check_config_area, check_page

_record_header = f.RecordHeader.compile()


def logger_dir(out_dir, logger_id):
    """Where everything of one logger goes: OUT/<logger-id>/ (decimal id)."""
    return Path(out_dir) / str(logger_id)


def dump_path(out_dir, logger_id):
    return logger_dir(out_dir, logger_id) / f"logger-{logger_id}.dump"
_CRC_SIZE = 4


@dataclasses.dataclass(frozen=True)
class Record:
    address: int
    status: int  # formats.RecordStatus
    data: bytes
    offset: int  # where the record starts in the file
    index: int  # order of appearance: later records are newer


@dataclasses.dataclass
class Dump:
    """Everything readable in a dump file."""

    path: Path
    logger_id: int
    page_size: int
    records: list
    good_size: int  # bytes of header + intact records
    torn: str = ""  # why reading stopped early, "" if the file ended cleanly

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


def _parse_header(blob, path):
    if len(blob) < f.DUMP_HEADER_SIZE:
        raise DumpError(f"{path}: not a ledl dump (too short)")
    try:
        h = f.DumpHeader.parse(blob[: f.DUMP_HEADER_SIZE])
    except c.ConstructError:
        raise DumpError(f"{path}: not a ledl dump (no LEDLDUMP magic)") from None
    if h.version != f.DUMP_VERSION:
        raise DumpError(f"{path}: dump version {h.version}, this ledl reads {f.DUMP_VERSION}")
    return h


def _read_records(blob):
    """(records, good_size, torn reason) from the bytes after the file header."""
    records, pos = [], f.DUMP_HEADER_SIZE
    while pos < len(blob):
        end = pos + f.RECORD_HEADER_SIZE
        if end > len(blob):
            return records, pos, f"torn record header at byte {pos}"
        try:
            h = _record_header.parse(blob[pos:end])
        except c.ConstructError:
            return records, pos, f"no record magic at byte {pos}"
        data_end = end + h.length
        if data_end + _CRC_SIZE > len(blob):
            return records, pos, f"torn record at byte {pos} (file ends inside it)"
        crc = int.from_bytes(blob[data_end : data_end + _CRC_SIZE], "little")
        if f.crc32(blob[pos:data_end]) != crc:
            return records, pos, f"record CRC fails at byte {pos}"
        records.append(Record(h.address, h.status, blob[end:data_end], pos, len(records)))
        pos = data_end + _CRC_SIZE
    return records, pos, ""


def read_dump(path):
    """Read a dump file; a torn tail is reported in `Dump.torn`, not raised."""
    path = Path(path)
    try:
        blob = path.read_bytes()
    except OSError as exc:
        raise DumpError(f"{path}: cannot read ({exc.strerror})") from None
    h = _parse_header(blob, path)
    records, good, torn = _read_records(blob)
    return Dump(path, h.logger_id, h.page_size, records, good, torn)


def encode_record(address, data, status):
    head = f.RecordHeader.build(dict(address=address, length=len(data), status=status))
    return head + data + f.crc32(head, data).to_bytes(4, "little")


class DumpWriter:
    """Appends records to a dump, creating it (or cutting a torn tail) first."""

    def __init__(self, path, logger_id):
        self.path = Path(path)
        self.cut = ""  # a torn tail removed when the file was opened
        if self.path.exists():
            dump = read_dump(self.path)
            if dump.logger_id != logger_id:
                raise DumpError(
                    f"{self.path}: dump of logger {dump.logger_id}, not {logger_id}"
                )
            self._file = open(self.path, "r+b")
            if dump.torn:
                self.cut = dump.torn
                self._file.truncate(dump.good_size)
            self._file.seek(dump.good_size)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "xb")
            header = dict(version=f.DUMP_VERSION, page_size=f.PAGE_SIZE, logger_id=logger_id)
            self._write(f.DumpHeader.build(header))
            _fsync_dir(self.path.parent)

    def append(self, address, data, status):
        self._write(encode_record(address, bytes(data), status))

    def _write(self, blob):
        self._file.write(blob)
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self):
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _fsync_dir(directory):
    # Makes the new file's directory entry durable too (POSIX); harmless elsewhere.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
