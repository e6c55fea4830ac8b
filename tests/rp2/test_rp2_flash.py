"""`ledl flash` / `make flash`: the bundle goes onto a board with mpremote.

The board here is the MicroPython unix port's REPL on a pty (its file system a temporary
folder, `machine` the simulated one so that `reset` ends it), reached by mpremote through
a second pty, as a Pico's USB serial port would be."""
import json
import os
import select
import subprocess
import threading

import pytest
from click.testing import CliRunner

from ledl.transfer import flash as fl
from ledl.cli import cli
from ledlsim import build_firmware
from ledlsim.line import open_pty
from micropython_runner import BIN, ROOT


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    out = tmp_path_factory.mktemp("bundle")
    build_firmware.build(out)
    return out


class UnixBoard:
    def __init__(self, fs):
        self.fs = fs
        ma, sa, _ = open_pty()
        self._mb, self._sb, self.port = open_pty()
        env = dict(os.environ, MICROPYPATH=str(ROOT / "sim" / "ledlsim" / "parts" / "mpy"))
        self.proc = subprocess.Popen([str(BIN / "micropython")], stdin=sa, stdout=sa,
                                     stderr=sa, cwd=fs, env=env)
        os.close(sa)
        self._ma = ma
        self._stop = False
        self._t = threading.Thread(target=self._bridge, daemon=True)
        self._t.start()

    def _bridge(self):
        while not self._stop:
            ready, _, _ = select.select([self._ma, self._mb], [], [], 0.1)
            for fd in ready:
                try:
                    data = os.read(fd, 4096)
                except OSError:
                    return
                os.write(self._mb if fd == self._ma else self._ma, data)

    def close(self):
        self._stop = True
        self._t.join(2)
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for fd in (self._ma, self._mb, self._sb):
            os.close(fd)


def test_flash_copies_the_bundle_writes_the_configuration_and_resets(tmp_path, bundle):
    (tmp_path / "ledlfw").mkdir()
    (tmp_path / "ledlfw" / "stale.py").write_text("raise ImportError\n")
    board = UnixBoard(tmp_path)
    try:
        config = tmp_path.parent / "cfg.json"
        config.write_text(json.dumps({"channels": [{"name": "x", "input": 3}]}))
        r = CliRunner().invoke(cli, ["flash", "--port", board.port, "--logger-id", "7",
                                     "--config", str(config), "--bundle", str(bundle)])
        assert r.exit_code == 0, r.output
        assert board.proc.wait(10) == 97  # machine.reset(): the simulated board restarts
    finally:
        board.close()
    assert (tmp_path / "main.py").read_bytes() == (bundle / "main.py").read_bytes()
    for mpy in (bundle / "ledlfw").glob("*.mpy"):
        assert (tmp_path / "ledlfw" / mpy.name).read_bytes() == mpy.read_bytes()
    assert not (tmp_path / "ledlfw" / "stale.py").exists()
    assert json.loads((tmp_path / "ledl-config.json").read_text()) == {
        "channels": [{"name": "x", "input": 3}], "logger_id": 7}


def test_flash_refuses_when_no_board_answers(bundle):
    master, slave, port = open_pty()  # a port where nothing answers
    try:
        with pytest.raises(fl.FlashError, match=f"no board answers on {port}"):
            fl.flash(port, bundle=bundle, probe_timeout=3)
    finally:
        os.close(master)
        os.close(slave)
    r = CliRunner().invoke(cli, ["flash", "--port", "/dev/ttyLEDL-NONE", "--bundle",
                                 str(bundle)])
    assert r.exit_code != 0
    last = r.output.strip().splitlines()[-1]
    assert last.startswith("Error: no board answers on /dev/ttyLEDL-NONE"), r.output


@pytest.mark.parametrize("line, ok", [
    ("ledl-probe 1.29.0 2822 linux [GCC 12.2.0] version", True),  # the unix port here
    ("ledl-probe 1.23.0 4870 Raspberry Pi Pico with RP2040", True),  # 6.3, armv6m
    ("ledl-probe 1.22.2 4614 Raspberry Pi Pico with RP2040", False),  # .mpy 6.2
    ("ledl-probe 1.19.1 0 Raspberry Pi Pico with RP2040", False),
])
def test_the_boards_micropython_must_load_mpy_6_3(line, ok):
    if ok:
        assert fl.check_board("/dev/ttyACM0", line + "\n")[:2] >= (1, 23)
    else:
        with pytest.raises(fl.FlashError, match=r"on /dev/ttyACM0 runs MicroPython 1\.(22|19)"
                                                r".*needs MicroPython 1\.23 or later"):
            fl.check_board("/dev/ttyACM0", line)


def test_flash_without_a_bundle_says_how_to_build_one(tmp_path):
    r = CliRunner().invoke(cli, ["flash", "--port", "/dev/null", "--bundle", str(tmp_path)])
    assert r.exit_code != 0 and "make firmware" in r.output
