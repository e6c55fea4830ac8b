"""`ledl estimate` end to end: the rig's calibration run and a stiff-boom rudder doublet
in calm air on the same simulated logger (`ledl sim --param ...` through SimLogger),
downloaded, calibrated by `ledl calibrate`, converted to engineering units and fitted.
The simulator's parameters are the truth to check against, never an input."""
import json
import shutil
import signal
import subprocess
import sys

import pytest
from click.testing import CliRunner

from ledl.cli import cli
from ledlsim.server import DEFAULT_LOGGER_ID, SimLogger

START = 1765600000
PARAMS = {"control_through_boom": "false", "atmosphere.sigma_uv": "0",
          "atmosphere.sigma_w": "0"}
TRUTH = {"Cy_beta": -0.004048, "Cy_dr": 0.003210, "Cl_beta": -0.001501, "Cl_r": 0.1456,
         "Cn_beta": 0.0001996, "Cn_r": -0.0511, "Cn_dr": -0.001197}


def _ledl(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def _sim_process(*args):
    from pathlib import Path
    exe = shutil.which("ledl", path=str(Path(sys.executable).parent))
    return subprocess.Popen([exe, "sim", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("est")
    sheet, memory, out = tmp / "sheet.toml", tmp / "memory.bin", tmp / "out"
    proc = _sim_process("--scenario", "calibration", "--sheet", sheet, "--memory", memory,
                        "--speed", "40", "--start-time", START)
    try:
        port = proc.stdout.readline().strip()
        assert port.startswith("/dev/"), proc.stderr.read()
        r = _ledl("download", "--no-report", "--port", port, "--out", out)
        assert r.exit_code == 0, r.output
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)
    folder = out / str(DEFAULT_LOGGER_ID)
    r = _ledl("calibrate", folder / "flight-001.h5", "--sheet", sheet)
    assert r.exit_code == 0, r.output
    with SimLogger(flights=[25], speed=40, scenario="rudder-doublet", memory=memory,
                   start_time=START + 3600, params=PARAMS) as sim:
        r = _ledl("download", "--no-report", "--port", sim.port, "--out", out)
        assert r.exit_code == 0, r.output
    return folder / "flight-002.h5"


def test_estimate_on_a_downloaded_calibrated_flight(flight, tmp_path):
    out = tmp_path / "lag.json"
    r = _ledl("estimate", flight, "--json", out)
    assert r.exit_code == 0, r.output
    data = json.loads(out.read_text())
    p = data["parameters"]
    assert data["converged"]
    tau = p["tau"]
    assert abs(tau["estimate"] - 0.14) <= 0.03 and tau["cr_bound"] < 0.03
    z = {n: (p[n]["estimate"] - v) / p[n]["cr_bound"] for n, v in TRUTH.items()}
    assert all(abs(v) <= 3 for v in z.values()), z
