"""The catalogue's tables and their numbered migrations (`PRAGMA user_version`).

`OUT/campaign.sqlite` is an index of the files under OUT (flight HDF5 files with their
manoeuvre table, tags and estimate groups): every row can be made again from them
(`ledl catalog OUT --rebuild`). A flight is keyed by its path relative to OUT
(`7/flight-003.h5`), so the same files give the same rows whatever order they come in.

Migrations are applied in order, each in one transaction, and the version is the number
of migrations applied. A migration that adds derived content (a column the files can
fill) marks every file stale (`provenance.sha256 = NULL`), so the next update reads them
all again: an index is always migrated forward, never left half-filled.
"""
import sqlite3
from pathlib import Path

from ..errors import LedlError

FILE_NAME = "campaign.sqlite"
BUSY_TIMEOUT_S = 10.0     # another ledl process writing: wait (a download's hook, say)

MIGRATIONS = (
    # 1: the index of loggers, flights, manoeuvres, estimates and where they come from
    """
    CREATE TABLE loggers (
        logger_id   INTEGER PRIMARY KEY,
        folder      TEXT,           -- relative to OUT
        firmware    TEXT,           -- of its newest flight
        flights     INTEGER,
        first_start REAL,           -- Unix s
        last_start  REAL
    );
    CREATE TABLE flights (
        flight      TEXT PRIMARY KEY,   -- path relative to OUT: 7/flight-003.h5
        logger_id   INTEGER,
        number      INTEGER,
        start_time  TEXT,           -- ISO 8601 UTC, or "unknown"
        start_unix  REAL,
        duration_s  REAL,
        frames      INTEGER,
        lost_frames INTEGER,
        gaps        INTEGER,
        marks       INTEGER,
        calibration TEXT,           -- one line: which file, how many channels
        firmware    TEXT,
        notes       TEXT,
        mount       TEXT,           -- lateral | longitudinal | the axes as text
        trim_speed  REAL,           -- m/s, median airspeed of trimmed flight (measured)
        speed_low   REAL,           -- m/s, 10th and 90th percentiles of it
        speed_high  REAL,
        powered     INTEGER,        -- 1 pedalling line seen, 0 not, NULL cannot tell
        pedal_hz    REAL,           -- its frequency
        launch      TEXT,           -- towed | free | NULL (from the notes)
        judged      INTEGER         -- 1 when the file holds a manoeuvre table
    );
    CREATE TABLE manoeuvres (
        flight      TEXT REFERENCES flights(flight) ON DELETE CASCADE,
        number      INTEGER,        -- from 1, as the debrief numbers them
        type        TEXT,
        start       REAL,           -- s on the flight's time axis
        "end"       REAL,
        inputs      TEXT,           -- comma separated
        verdict     TEXT,           -- estimation | qualitative | refly
        reasons     TEXT,           -- "; " separated
        trim_speed  REAL,           -- m/s, median airspeed in the 5 s before
        PRIMARY KEY (flight, number)
    );
    CREATE TABLE estimates (
        flight      TEXT REFERENCES flights(flight) ON DELETE CASCADE,
        model       TEXT,           -- lag | rigid | ...
        method      TEXT,           -- output_error | ...
        manoeuvres  TEXT,           -- JSON [[start, end], ...] of the set fitted
        speed       REAL,           -- m/s, mean over that set
        parameter   TEXT,
        estimate    REAL,           -- NULL: not identified
        bound       REAL,           -- corrected Cramer-Rao bound, 1 sigma; NULL: fixed
        identified  INTEGER,
        fixed       INTEGER,
        units       TEXT,
        PRIMARY KEY (flight, model, parameter)
    );
    CREATE TABLE provenance (
        path        TEXT PRIMARY KEY,   -- relative to OUT
        sha256      TEXT,           -- NULL: to be read again
        size        INTEGER,
        mtime_ns    INTEGER,
        made_by     TEXT,           -- the ledl version that wrote the file
        indexed_by  TEXT,           -- the ledl version that read it
        problem     TEXT            -- NULL, or why the file was skipped
    );
    """,
    # 2: tags (what no sensor shows, `ledl tag`) and the indices `ledl find` uses
    """
    CREATE TABLE tags (
        flight      TEXT REFERENCES flights(flight) ON DELETE CASCADE,
        key         TEXT,
        value       TEXT,
        PRIMARY KEY (flight, key)
    );
    ALTER TABLE flights ADD COLUMN tags TEXT;    -- JSON object, as in the file
    CREATE INDEX manoeuvres_by_type ON manoeuvres(type, verdict);
    CREATE INDEX tags_by_key ON tags(key, value);
    UPDATE provenance SET sha256 = NULL;
    """,
)
VERSION = len(MIGRATIONS)
TABLES = ("loggers", "flights", "manoeuvres", "estimates", "provenance", "tags")


class CatalogueError(LedlError):
    """The catalogue cannot be opened or is of a newer ledl."""


def migrate(db, upto=VERSION):
    """Apply the migrations not yet applied, up to `upto`; returns the version."""
    have = db.execute("PRAGMA user_version").fetchone()[0]
    if have > VERSION:
        raise CatalogueError(f"catalogue schema {have} is newer than this ledl's ({VERSION}):"
                             " update ledl, or rebuild it (ledl catalog OUT --rebuild)")
    for number in range(have + 1, upto + 1):
        try:
            db.executescript(f"BEGIN; {MIGRATIONS[number - 1]}; PRAGMA user_version = "
                             f"{number}; COMMIT;")
        except sqlite3.Error:
            if db.in_transaction:
                db.execute("ROLLBACK")
            raise
    return db.execute("PRAGMA user_version").fetchone()[0]


def connect(path, upto=VERSION):
    """Open (creating) the catalogue at `path`, migrated to the current schema."""
    path = Path(path)
    try:
        db = sqlite3.connect(path, timeout=BUSY_TIMEOUT_S, isolation_level=None)
        db.execute("PRAGMA foreign_keys = ON")
        migrate(db, upto)
    except sqlite3.DatabaseError as exc:
        raise CatalogueError(f"{path}: not a ledl catalogue ({exc}); rebuild it with "
                             "ledl catalog OUT --rebuild") from None
    return db


def content(db):
    """Every row of every table, sorted: what two catalogues must share to be the same
    index (rebuild twice, or update versus rebuild)."""
    out = {}
    for table in TABLES:
        cols = [r[1] for r in db.execute(f"PRAGMA table_info({table})")]
        rows = db.execute(f"SELECT * FROM {table}").fetchall()
        out[table] = (cols, sorted(rows, key=repr))
    out["user_version"] = db.execute("PRAGMA user_version").fetchone()[0]
    return out
