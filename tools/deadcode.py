"""The dead-code check of `make lint`: vulture over the three CPython programs, with the
tests, benchmarks and firmware counted as users. Fails on unused functions, classes,
methods and imports (unused variables and attributes are mostly dataclass fields and
click parameters: vulture cannot tell, so they are not judged)."""
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
JUDGED = re.compile(r"^(host|sim|model)/.*: unused (function|class|method|import) ")


def main():
    run = subprocess.run([sys.executable, "-m", "vulture", "host/ledl", "sim/ledlsim",
                          "model/ledlmodel", "tests", "bench", "firmware",
                          "tools/vulture_whitelist.py", "--min-confidence", "60",
                          "--exclude", "sim/ledlsim/parts/mpy"],
                         cwd=REPO, capture_output=True, text=True)
    dead = [line for line in run.stdout.splitlines() if JUDGED.match(line)]
    for line in dead:
        print(line)
    if run.returncode not in (0, 3):  # 3: vulture found something (judged above)
        print(run.stderr.strip() or f"vulture exit {run.returncode}")
        return 1
    return 1 if dead else 0


if __name__ == "__main__":
    sys.exit(main())
