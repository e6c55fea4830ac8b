"""Small real inputs for the safety tests: a dump of a flight with the logger's channel
names (pages as the firmware writes them, tests/host/pagebuilder.py), its conversion
with a calibration, and the CLI run in-process."""
import hashlib
import signal
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from click.testing import CliRunner

import pagebuilder as pb
from ledl import formats as f
from ledl.cli import cli
from ledl.errors import Exit
from ledl.store.dump import DumpWriter

NAMES = ("rwing", "lwing", "tail_up", "tail_side", "gyro1", "gyro2", "accel1", "accel2",
         "elevator", "rudder", "aileron", "alpha", "beta", "airspeed", "vref", "spare")
AXES = {"gyro1": "z", "gyro2": "x", "accel1": "y", "accel2": "z"}
LOGGER_ID = pb.LOGGER_ID
START = 1765600000.25
PER_PAGE = 60  # frames per data page (16 channels, plain: 1920 bytes hold 60)
# the documented exit statuses (docs/HOST.md "Exit codes"); 2 is click's usage error
DOCUMENTED = {int(e) for e in Exit}

CALIBRATION = f"""logger_id = {LOGGER_ID}
reference_channel = "vref"

[[channels.rudder]]
date = 2025-01-01
units = "degree"
coefficients = [-30.0, 0.0146]

[[channels.beta]]
date = 2025-01-01
units = "degree"
coefficients = [-20.0, 0.01]

[[channels.gyro1]]
date = 2025-01-01
units = "degree/s"
coefficients = [-50.0, 0.0244]
"""


CONTROLS = [NAMES.index(n) for n in ("elevator", "rudder", "aileron")]


def signals(first, n, seed=0):
    """(n, 16) counts: a slow sine per sensor, different phases, a little noise; the
    controls held at trim (no manoeuvres: the report stays quick)."""
    t = (first + np.arange(n))[:, None] / 20.0
    rng = np.random.default_rng(seed + first)
    x = 2048 + 600 * np.sin(2 * np.pi * 0.2 * t + np.arange(16)[None, :])
    x[:, CONTROLS] = 2048
    return np.rint(x + rng.normal(0, 2, x.shape)).astype(np.int16)


def flight_pages(number, first_seq, n_frames, marks=(40,), end=True, seed=0):
    channels = [{"name": n, "input": i, "axis": AXES.get(n), "desc": n}
                for i, n in enumerate(NAMES)]
    header = pb.flight_header(number, 16, START + 1000 * number, channels=channels)
    pages, seq = [(first_seq, pb.build_page(first_seq, number, kind=1, header=header))], \
        first_seq + 1
    for first in range(0, n_frames, PER_PAGE):
        k = min(PER_PAGE, n_frames - first)
        events = [(m, pb.MARK, 2, i + 1) for i, m in enumerate(marks) if first <= m < first + k]
        if end and first + k == n_frames:
            events.append((n_frames, pb.END, 0, 0))
        pages.append((seq, pb.build_page(seq, number, first_frame=first,
                                         samples=signals(first, k, number + seed),
                                         events=events)))
        seq += 1
    return pages


def write_dump(path, flights=((1, 400),), drop_last=0, seed=0):
    """A dump of the given (number, frames) flights; drop_last: leave off that many of
    the last pages (a shorter download); seed: other data."""
    pages, seq = [], 10
    for number, n in flights:
        new = flight_pages(number, seq, n, seed=seed)
        pages, seq = pages + new, seq + len(new)
    pages = pages[:len(pages) - drop_last] if drop_last else pages
    with DumpWriter(path, LOGGER_ID) as w:
        w.append(0, pb.config_area({"logger_id": LOGGER_ID}), f.RecordStatus.RAW)
        for s, raw in pages:
            w.append(f.page_address(s), raw, f.RecordStatus.VERIFIED)
    return Path(path)


def converted(folder, flights=((1, 400),), calibrated=True):
    """folder/logger-<id>.dump converted in place: (dump, [flight files])."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    dump = write_dump(folder / f"logger-{LOGGER_ID}.dump", flights)
    if calibrated:
        (folder / "calibration.toml").write_text(CALIBRATION)
    r = run("convert", str(dump))
    assert r.exit_code == 0, r.output
    return dump, sorted(folder.glob("flight-*.h5"))


def digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class Hang(BaseException):
    """Not an Exception: the CLI's last-resort handler must not turn it into a line."""


@contextmanager
def no_hang(seconds):
    """Fail instead of hanging (a FIFO read, an endless loop): SIGALRM after `seconds`."""
    def ring(*_):
        raise Hang(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, ring)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def run(*args, seconds=60):
    with no_hang(seconds):
        return CliRunner().invoke(cli, [str(a) for a in args])


def one_line(result, codes=None):
    """The error line of a failed command, checked: a documented non-zero status (or
    one of `codes`), one line, no traceback, no 'internal error'."""
    assert result.exit_code != 0, result.output
    assert result.exit_code in (codes or DOCUMENTED), (result.exit_code, result.output)
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    errors = [ln for ln in result.output.splitlines() if ln.startswith("Error")]
    assert len(errors) == 1, result.output
    assert "Traceback" not in result.output and "internal error" not in result.output, \
        result.output
    return errors[0]


def clean(result):
    """A run that succeeded or failed as documented: never a traceback or a bug line."""
    assert isinstance(result.exception, (SystemExit, type(None))), repr(result.exception)
    assert result.exit_code in DOCUMENTED, (result.exit_code, result.output)
    assert "Traceback" not in result.output and "internal error" not in result.output, \
        result.output
    if result.exit_code:
        one_line(result)
    return result
