"""Put the firmware on a logger board with mpremote (`ledl flash`, `make flash`).

Steps, each one mpremote command on PORT (docs/HARDWARE.md, "First power-up"):

1. probe: the board must answer at its REPL (mpremote stops a running main.py with
   Ctrl-C); a port where nothing answers is refused with one line;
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
PROBE = "import sys; print('ledl-probe', sys.implementation._machine)"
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
            if proc is None:
                raise FlashError(f"{what}: mpremote timed out after {timeout} s on {port}")
            if proc.returncode != 0 and not may_fail:
                raise FlashError(f"{what} failed on {port}: {_last_line(proc)}")
            done.append(what)
    return done
