"""The board code type-checks against the rp2 port's own API (PyPI micropython-rp2-stubs,
with micropython-stdlib-stubs as the standard library), run with mypy.

The stubs are laid out as their authors intend (`pip install --target typings`): one
folder that is both the search path and the typeshed. Errors inside the stubs are not
ours and are silenced; board_rp2.py and main.py are checked, untyped bodies included."""
import importlib.metadata as md
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHECKED = ["ledlfw/board_rp2.py", "ledlfw/mb85rs4mt.py", "ledlfw/mcp3208.py", "main.py"]


def _typings(out):
    for dist in ("micropython-rp2-stubs", "micropython-stdlib-stubs"):
        try:
            d = md.distribution(dist)
        except md.PackageNotFoundError:
            pytest.fail(f"{dist} is not installed (pip install -e '.[dev]')")
        for f in d.files or ():
            if f.suffix == ".pyi" or f.parts[0] == "stdlib":
                dst = out / f
                dst.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(d.locate_file(f), dst)
    return out


def _mypy(tmp_path, files, cwd):
    typings = _typings(tmp_path / "typings")
    ini = tmp_path / "mypy.ini"
    ini.write_text(f"""[mypy]
mypy_path = {typings}
custom_typeshed_dir = {typings}
no_site_packages = True
follow_imports = silent
ignore_errors = True
[mypy-ledlfw.board_rp2,main]
ignore_errors = False
check_untyped_defs = True
""")
    return subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(ini),
                           "--cache-dir", str(tmp_path / "cache"), *files],
                          cwd=cwd, capture_output=True, text=True, timeout=300)


def test_board_rp2_type_checks_against_the_rp2_stubs(tmp_path):
    proc = _mypy(tmp_path, CHECKED, ROOT / "firmware")
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_check_catches_a_wrong_machine_call(tmp_path):
    bad = tmp_path / "fw"
    (bad / "ledlfw").mkdir(parents=True)
    (bad / "ledlfw" / "__init__.py").write_text("")
    (bad / "ledlfw" / "board_rp2.py").write_text(
        "from machine import SPI, Pin\n"
        "spi = SPI(0, baudrate=1000000, sck=Pin(18))\n"
        "spi.write_readinto(b'abc')\n")  # the read buffer is missing
    proc = _mypy(tmp_path, ["ledlfw/board_rp2.py"], bad)
    assert proc.returncode != 0 and "write_readinto" in proc.stdout, proc.stdout
