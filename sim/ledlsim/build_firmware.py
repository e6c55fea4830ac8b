"""Precompile the firmware with mpy-cross: `python -m ledlsim.build_firmware --out DIR`.

Every `firmware/*.py` and `firmware/ledlfw/*.py` is compiled to `.mpy` for `--arch`
(default armv6m, the RP2040) into DIR, keeping the tree. `main.py` and `boot.py` stay
source (a board runs `main.py`, never `main.mpy`), but are compiled too, to check them.
Exits non-zero with mpy-cross's message on the first file that fails.
"""

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from .logger_proc import REPO

FIRMWARE = REPO / "firmware"
MPY_CROSS = Path(sys.executable).parent / "mpy-cross"
KEEP_SOURCE = ("main.py", "boot.py")
# The unix-port board and entry are compiled (every file must build for the board's
# architecture) but left out of the bundle: a board never imports them.
UNIX_ONLY = ("main_unix.py", "board_unix.py")


class BuildError(Exception):
    pass


def sources(root=FIRMWARE):
    """The firmware files to build, relative to `root`."""
    return sorted(p.relative_to(root) for pattern in ("*.py", "ledlfw/*.py")
                  for p in root.glob(pattern))


def compile_one(src, dst, arch, mpy_cross=MPY_CROSS, name=None):
    """Compile `src` to `dst`; raise BuildError with mpy-cross's message on failure."""
    cmd = [str(mpy_cross), f"-march={arch}", "-o", str(dst), "-s", name or src.name, str(src)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"{src}: mpy-cross failed\n{result.stderr.strip()}")


def build(out, arch="armv6m", root=FIRMWARE, mpy_cross=MPY_CROSS):
    """Build every firmware file into `out`; returns the files written."""
    out, written = Path(out), []
    with tempfile.TemporaryDirectory() as scratch:
        for rel in sources(root):
            src = root / rel
            (out / rel).parent.mkdir(parents=True, exist_ok=True)
            if rel.name in UNIX_ONLY:
                compile_one(src, Path(scratch) / "check.mpy", arch, mpy_cross, str(rel))
                continue
            if rel.name in KEEP_SOURCE:
                compile_one(src, Path(scratch) / "check.mpy", arch, mpy_cross)
                dst = out / rel
                shutil.copyfile(src, dst)
            else:
                dst = (out / rel).with_suffix(".mpy")
                compile_one(src, dst, arch, mpy_cross, str(rel))
            written.append(dst)
    return written


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m ledlsim.build_firmware",
                                description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="output directory (the tree is kept)")
    p.add_argument("--arch", default="armv6m",
                   help="mpy-cross -march: armv6m (RP2040), armv7m (RP2350), x64, ...")
    args = p.parse_args(argv)
    try:
        written = build(args.out, args.arch)
    except BuildError as e:
        print(e, file=sys.stderr)
        return 1
    print(f"{len(written)} files for {args.arch} in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
