# firmware/main.py on the simulated board: a pending configuration, a fault at boot.
import os
import json
from mpytest import run, raises
from rp2sim import world
import wiring
import main as firmware_main


class Stop(KeyboardInterrupt):
    pass


def _boot():
    got = []

    def before_run(board, logger):
        got.append((board, logger))
        raise Stop()
    raises(Stop, firmware_main.main, before_run)
    return got[0]


def _clean():
    for name in ("ledl-config.json", "ledl-config.json.applied", "ledl-config.json.rejected"):
        try:
            os.remove(name)
        except OSError:
            pass


def test_a_pending_configuration_is_applied_once():
    _clean()
    wiring.wire()
    chans = [{"name": "a%d" % i, "input": 15 - i} for i in range(4)]
    with open("ledl-config.json", "w") as f:
        json.dump({"logger_id": 4242, "channels": chans}, f)
    board, logger = _boot()
    assert logger.config["logger_id"] == 4242
    assert [c["input"] for c in logger.config["channels"]] == [15, 14, 13, 12]
    assert "ledl-config.json.applied" in os.listdir() and "ledl-config.json" not in os.listdir()
    assert board.fill is not None and not board.fill()
    assert not [t for t in world.timers if t.active]  # stopped on the way out
    _clean()


def test_a_bad_configuration_is_set_aside():
    _clean()
    wiring.wire()
    with open("ledl-config.json", "w") as f:
        f.write('{"no_such_key": 1}')
    board, logger = _boot()
    assert "ledl-config.json.rejected" in os.listdir()
    _clean()


run(globals())
