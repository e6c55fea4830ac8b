"""A simulated rp2 board end to end: firmware/main.py with board_rp2.py and the logger on
the simulated parts (sim/ledlsim/parts/mpy/main_rp2sim.py) behind ledlsim's paced line,
downloaded with `ledl download`."""
import re

from click.testing import CliRunner

from ledl.cli import cli
from ledl.store.dump import read_dump
from ledlsim.parts import RP2_FIRMWARE
from ledlsim.server import SimLogger

SPEED = 10
START = 1765600000.0


def _sim(speed=SPEED, **kw):
    extra = kw.pop("extra_args", ())
    return SimLogger(firmware=RP2_FIRMWARE, speed=speed, start_time=START,
                     micropython_args=["-X", "heapsize=8M"], extra_args=extra, **kw)


def test_a_flight_recorded_on_the_rp2_board_downloads_bit_for_bit(tmp_path):
    # the tick counters wrap 30 s into the 40 s of flights
    with _sim(flights=[25, 15], logger_id=77, seed=3,
              extra_args=["--ticks-to-wrap-ms", "30000"]) as sim:
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path)])
        assert r.exit_code == 0, r.output
        memory = sim.memory_path.read_bytes()
    assert "logger 77:" in r.output and "0 damaged" in r.output, r.output
    dump = read_dump(next((tmp_path / "77").glob("*.dump")))
    pages = dump.best_pages()
    assert {info.flight for info, _ in pages} == {1, 2}
    for info, rec in pages:
        assert info.valid and rec.data == memory[rec.address:rec.address + 2048]
    # 20 Hz frames; the FRAM writes' bus time adds a tick now and then in fast-forward
    frames = {int(n): int(f)
              for n, f in re.findall(r"flight (\d+): (\d+) frames, 0 gaps", r.output)}
    assert 500 <= frames[1] <= 502 and 300 <= frames[2] <= 302, r.output


def test_recording_live_over_the_link(tmp_path):
    # x2: the simulated parts are Python on MicroPython, ~2000 timer ticks a second of
    # real time at x10, and a loaded machine could not also answer the UART in time
    # (IDENTIFY unanswered); what is tested is the board answering while it records
    with _sim(flights=[], logger_id=78, speed=2) as sim:
        runner = CliRunner()
        assert runner.invoke(cli, ["start", "--port", sim.port]).exit_code == 0
        r = runner.invoke(cli, ["info", sim.port])
        assert r.exit_code == 0 and " rec " in r.output, r.output
        r = runner.invoke(cli, ["stop", "--port", sim.port])
        assert r.exit_code == 0 and "stopped flight 1" in r.output, r.output
        sim.check()
