"""Put the firmware on a logger board with mpremote (`ledl flash`, `make flash`).

Steps, each one mpremote command on PORT (docs/HARDWARE.md, "First power-up"):

1. probe: the board must answer at its REPL (mpremote stops a running main.py with
   Ctrl-C); a port where nothing answers is refused with one line, and so is a board
   whose MicroPython cannot load the bundle (mpy-cross 1.29 writes .mpy 6.3, which
   MicroPython before 1.23 refuses): checked before anything is copied;
2. remove the old `ledlfw/` (stale `.py` files there would shadow the new `.mpy`);
3. copy the bundle that `make firmware` built (build/firmware/: `main.py` and
   `ledlfw/*.mpy`) with `fs cp -r`;
4. write the configuration: `ledl-config.json`, the same JSON object of changes as the
   SET_CONFIG command takes (logger id, channel table, ...), which main.py applies at
   the next boot and renames to `ledl-config.json.applied`;
5. reset the board, which boots into the logger.

mpremote quirks handled here: a directory is copied to `:.`, not `:`; `fs rm -r` of
a missing folder fails (ignored); `fs mkdir` is never used; `resume` after `connect`
skips the soft reset (so the same steps work against the unix port's REPL, which the
tests use as a board); the probe has its own short timeout, since mpremote waits
forever on a port where nothing answers.
"""
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from ..errors import LedlError

BUNDLE = Path(__file__).resolve().parents[2] / "build" / "firmware"
CONFIG_NAME = "ledl-config.json"
PROBE = ("import sys; i = sys.implementation; print('ledl-probe', "
         "'%d.%d.%d' % i.version[:3], getattr(i, '_mpy', 0), i._machine)")
MIN_MICROPYTHON = (1, 23)  # the first to load .mpy 6.3 (what mpy-cross 1.29 writes)
MPY = (6, 3)  # .mpy version of the bundle: major, sub-version
TIMEOUT_S = 60
PROBE_TIMEOUT_S = 10  # mpremote waits forever on a port where nothing answers


class FlashError(LedlError):
    """The board could not be flashed."""


def mpremote_cmd():
    exe = Path(sys.executable).parent / "mpremote"
    if exe.exists():
        return [str(exe)]
    found = shutil.which("mpremote")
    if found:
        return [found]
    return [sys.executable, "-m", "mpremote"]


def configuration(logger_id=None, config=None):
    """The configuration changes written to the board: `config` (a dict of SET_CONFIG
    changes, e.g. from a JSON file) with `logger_id` on top."""
    changes = dict(config or {})
    if logger_id is not None:
        if not 0 <= logger_id <= 0xFFFFFFFF:
            raise FlashError("logger id: 0..4294967295")
        changes["logger_id"] = logger_id
    return changes


def check_bundle(bundle=BUNDLE):
    bundle = Path(bundle)
    if not (bundle / "main.py").is_file() or not list(bundle.glob("ledlfw/*.mpy")):
        raise FlashError(f"no firmware bundle in {bundle}: run `make firmware` first")
    return bundle


def check_board(port, probe_output):
    """The board's MicroPython version (tuple) from the probe's output; FlashError (one
    line) when it cannot load the bundle's .mpy files."""
    import re

    m = re.search(r"ledl-probe (\d+)\.(\d+)\.(\d+) (\d+)", probe_output)
    if m is None:
        raise FlashError(f"the board on {port} did not say its MicroPython version")
    version = tuple(int(x) for x in m.groups()[:3])
    mpy = int(m.group(4))
    board_mpy = (mpy & 0xFF, (mpy >> 8) & 3) if mpy else None
    too_old = version[:2] < MIN_MICROPYTHON or (board_mpy and (
        board_mpy[0] != MPY[0] or board_mpy[1] < MPY[1]))
    if too_old:
        reads = f" (reads .mpy {board_mpy[0]}.{board_mpy[1]})" if board_mpy else ""
        raise FlashError(
            f"the board on {port} runs MicroPython {'.'.join(map(str, version))}{reads}; "
            f"this firmware is .mpy {MPY[0]}.{MPY[1]} and needs MicroPython "
            f"{'.'.join(map(str, MIN_MICROPYTHON))} or later: update the board first "
            f"(docs/HARDWARE.md)")
    return version


def plan(port, bundle, config_path):
    """The mpremote argument lists, in order: (what, args, may_fail)."""
    c = ["connect", port, "resume"]  # no soft reset on connect: the unix port would exit
    return [
        ("probe", c + ["exec", PROBE], False),
        ("remove old ledlfw", c + ["fs", "rm", "-r", ":ledlfw"], True),
        ("copy the bundle", c + ["fs", "cp", "-r", str(Path(bundle) / "ledlfw"), ":.",
                                 "+", "fs", "cp", str(Path(bundle) / "main.py"), ":main.py"],
         False),
        ("write the configuration", c + ["fs", "cp", str(config_path), ":" + CONFIG_NAME],
         False),
        ("reset", c + ["reset"], False),
    ]


def _run(args, timeout):
    try:
        return subprocess.run(mpremote_cmd() + args, capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return None


def _last_line(proc):
    text = (proc.stderr or proc.stdout or "").strip().splitlines()
    return text[-1] if text else f"exit code {proc.returncode}"


def flash(port, logger_id=None, config=None, bundle=BUNDLE, timeout=TIMEOUT_S,
          probe_timeout=PROBE_TIMEOUT_S, log=None):
    """Copy the bundle to the board on `port`, write its configuration, reset it.
    Returns the list of steps done. Raises FlashError (one line) when a step fails."""
    bundle = check_bundle(bundle)
    changes = configuration(logger_id, config)
    done = []
    with tempfile.TemporaryDirectory(prefix="ledl-flash-") as tmp:
        config_path = Path(tmp) / CONFIG_NAME
        config_path.write_text(json.dumps(changes, separators=(",", ":")))
        for what, args, may_fail in plan(port, bundle, config_path):
            if log:
                log(f"{what} ...")
            proc = _run(args, probe_timeout if what == "probe" else timeout)
            if what == "probe" and (proc is None or proc.returncode != 0
                                    or "ledl-probe" not in proc.stdout):
                why = "no answer" if proc is None else _last_line(proc)
                raise FlashError(f"no board answers on {port} ({why})")
            if what == "probe":
                version = check_board(port, proc.stdout)
                if log:
                    log(f"MicroPython {'.'.join(map(str, version))}")
            if proc is None:
                raise FlashError(f"{what}: mpremote timed out after {timeout} s on {port}")
            if proc.returncode != 0 and not may_fail:
                raise FlashError(f"{what} failed on {port}: {_last_line(proc)}")
            done.append(what)
    return done
