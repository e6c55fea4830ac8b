"""The golden vectors in tests/golden/ are what the firmware produces today, byte for byte.

If a firmware change alters them, the format or protocol changed: update docs/FORMAT.md or
docs/PROTOCOL.md, the host decoder, and regenerate with
`micropython tests/firmware/make_golden.py tests/golden` (MICROPYPATH=firmware:tests/firmware).
"""
import subprocess

from micropython_runner import ROOT, micropython_cmd, micropython_env

GOLDEN = ROOT / "tests" / "golden"


def test_firmware_reproduces_the_golden_vectors(tmp_path):
    script = ROOT / "tests" / "firmware" / "make_golden.py"
    proc = subprocess.run(micropython_cmd() + [str(script), str(tmp_path)],
                          env=micropython_env(), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for name in ("pages.bin", "pages.json", "exchanges.json", "rice_pages.bin",
                 "rice_pages.json", "arice_pages.bin", "arice_pages.json"):
        assert (tmp_path / name).read_bytes() == (GOLDEN / name).read_bytes(), name
