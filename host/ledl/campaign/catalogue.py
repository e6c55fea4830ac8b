"""Keeping `OUT/campaign.sqlite` in step with the files under OUT.

    update(OUT)     read what changed since the last update: a file whose size and
                    modification time are unchanged is not opened; one whose SHA-256 is
                    unchanged is not read again; a changed flight's rows are replaced
                    (never added twice); a file gone loses its rows
    rebuild(OUT)    the catalogue again from the files alone, into a new file that
                    replaces the old one whole

A file that cannot be read (damaged, not a flight) is recorded in `provenance` with its
problem and skipped; the rest are indexed. Tags live in the flight file: when a flight
is converted again (the file rewritten without them), update() writes the tags it knew
back into the new file, so re-converting never loses them.
"""
import dataclasses
import hashlib
import json
import os
from pathlib import Path

from ..errors import FormatError, LedlError
from . import schema

SKIP_DIRS = {"report", "campaign"}     # the debrief's and the campaign page's own folders


@dataclasses.dataclass
class UpdateReport:
    root: Path
    path: Path
    flights: int = 0            # in the catalogue after the update
    read: int = 0               # files read this time
    unchanged: int = 0
    removed: int = 0
    skipped: list = dataclasses.field(default_factory=list)    # (path, problem)
    notes: list = dataclasses.field(default_factory=list)

    def summary(self):
        text = (f"catalogue {self.path}: {self.flights} flights ({self.read} read, "
                f"{self.unchanged} unchanged, {self.removed} removed)")
        return text + (f", {len(self.skipped)} skipped" if self.skipped else "")


def root_of(path):
    """The campaign folder (OUT) a flight file, logger folder or OUT itself belongs to:
    OUT/<logger-id>/flight-NNN.h5 -> OUT; a folder with a catalogue is its own root."""
    p = Path(path)
    p = p if p.is_dir() else p.parent
    if (p / schema.FILE_NAME).exists():
        return p
    return p.parent if p.name.isdigit() else p


def flight_files(root):
    """Flight files of the campaign folder, sorted: OUT/flight-*.h5 and
    OUT/<folder>/flight-*.h5 (a logger's), never deeper (OUT may be a home folder), never
    the debrief's or the campaign page's own folders or hidden ones."""
    root = Path(root)
    found = list(root.glob("flight-*.h5"))
    for sub in root.iterdir():
        if sub.is_dir() and sub.name not in SKIP_DIRS and not sub.name.startswith("."):
            found += sub.glob("flight-*.h5")
    return sorted(p for p in found if p.is_file())


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _version():
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ledl")
    except PackageNotFoundError:
        return "unknown"


def _key(root, path):
    return Path(path).resolve().relative_to(Path(root).resolve()).as_posix()


def _forget(db, key):
    for table in ("manoeuvres", "estimates", "tags", "flights"):
        db.execute(f"DELETE FROM {table} WHERE flight = ?", (key,))


def _insert(db, rec):
    f = rec.flight
    cols = ", ".join(f'"{c}"' for c in f)
    db.execute(f"INSERT INTO flights ({cols}) VALUES ({', '.join('?' * len(f))})",
               tuple(f.values()))
    db.executemany("INSERT INTO manoeuvres VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                   rec.manoeuvres)
    db.executemany("INSERT INTO estimates VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                   rec.estimates)
    db.executemany("INSERT INTO tags VALUES (?, ?, ?)",
                   [(f["flight"], k, v) for k, v in sorted(rec.tags.items())])


def _tags_json(tags):
    return json.dumps(dict(sorted(tags.items())))


def _lost_tags(db, key, rec, path):
    """Tags the catalogue knew for a flight whose new file has none (converted again):
    written back into the file, so they survive. Returns the tags now in the file."""
    if rec.tags:
        return rec.tags
    known = dict(db.execute("SELECT key, value FROM tags WHERE flight = ?", (key,)))
    if not known:
        return rec.tags
    from .tags import write_tags

    write_tags(path, known)
    return known


def _refresh_loggers(db):
    db.execute("DELETE FROM loggers")
    db.execute("""
        INSERT INTO loggers (logger_id, folder, firmware, flights, first_start, last_start)
        SELECT logger_id, MIN(rtrim(flight, replace(flight, '/', ''))), NULL, COUNT(*),
               MIN(start_unix), MAX(start_unix)
        FROM flights WHERE logger_id IS NOT NULL GROUP BY logger_id""")
    db.execute("""
        UPDATE loggers SET firmware = (SELECT firmware FROM flights f
            WHERE f.logger_id = loggers.logger_id
            ORDER BY f.start_unix DESC, f.number DESC, f.flight LIMIT 1)""")


def _index(db, root, path, key, known, report, version):
    st = path.stat()
    row = known.get(key)
    if row and row[1] == st.st_size and row[2] == st.st_mtime_ns and row[0]:
        report.unchanged += 1
        return
    digest = sha256(path)
    if row and row[0] == digest:
        db.execute("UPDATE provenance SET size = ?, mtime_ns = ? WHERE path = ?",
                   (st.st_size, st.st_mtime_ns, key))
        report.unchanged += 1
        return
    from .scan import read_flight      # numpy, h5py, scipy: only when a file changed

    report.read += 1
    try:
        rec = read_flight(path, key)
    except FormatError as exc:
        problem = str(exc).replace(str(path), key)    # the same text wherever OUT is
        _forget(db, key)
        db.execute("INSERT OR REPLACE INTO provenance VALUES (?, ?, ?, ?, ?, ?, ?)",
                   (key, digest, st.st_size, st.st_mtime_ns, None, version, problem))
        return
    kept = _lost_tags(db, key, rec, path)
    if kept is not rec.tags:
        rec.tags = kept
        rec.flight["tags"] = _tags_json(kept)
        st, digest = path.stat(), sha256(path)
        report.notes.append(f"{key}: tags {_tags_json(kept)} kept across its "
                            "re-conversion")
    _forget(db, key)
    _insert(db, rec)
    db.execute("INSERT OR REPLACE INTO provenance VALUES (?, ?, ?, ?, ?, ?, ?)",
               (key, digest, st.st_size, st.st_mtime_ns, rec.made_by, version, None))


def update(root, db_path=None):
    """Bring the catalogue of the campaign folder `root` up to date; UpdateReport."""
    root = Path(root)
    if not root.is_dir():
        raise LedlError(f"{root}: no such folder")
    path = Path(db_path) if db_path else root / schema.FILE_NAME
    report = UpdateReport(root, path)
    version = _version()
    db = schema.connect(path)
    try:
        db.execute("BEGIN IMMEDIATE")
        known = {r[0]: r[1:] for r in
                 db.execute("SELECT path, sha256, size, mtime_ns FROM provenance")}
        seen = set()
        for f in flight_files(root):
            key = _key(root, f)
            seen.add(key)
            _index(db, root, f, key, known, report, version)
        for key in sorted(set(known) - seen):
            _forget(db, key)
            db.execute("DELETE FROM provenance WHERE path = ?", (key,))
            report.removed += 1
        _refresh_loggers(db)
        db.execute("COMMIT")
    except BaseException:
        if db.in_transaction:
            db.execute("ROLLBACK")
        raise
    finally:
        report.flights = db.execute("SELECT COUNT(*) FROM flights").fetchone()[0]
        report.skipped = sorted(db.execute(
            "SELECT path, problem FROM provenance WHERE problem IS NOT NULL"))
        db.close()
    return report


def rebuild(root):
    """The catalogue made again from the files alone (a new file, then renamed over the
    old one: readers never see it half-built)."""
    root = Path(root)
    target = root / schema.FILE_NAME
    tmp = root / f".{schema.FILE_NAME}.rebuild"
    for stale in (tmp, Path(f"{tmp}-journal")):
        if stale.exists():
            stale.unlink()
    try:
        report = update(root, tmp)
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()
    report.path = target
    return report


def open_catalogue(root, refresh=True):
    """A connection to root's catalogue, brought up to date first (refresh)."""
    root = Path(root)
    report = update(root) if refresh else None
    return schema.connect(root / schema.FILE_NAME), report
