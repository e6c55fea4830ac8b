"""The shape docs/ARCHITECTURE.md promises: which way imports go, module sizes, the host
running without the simulator."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SIDES = {"firmware": REPO / "firmware" / "ledlfw", "model": REPO / "model" / "ledlmodel",
         "host": REPO / "host" / "ledl", "sim": REPO / "sim" / "ledlsim"}
TOP = {"ledlfw": "firmware", "ledlmodel": "model", "ledl": "host", "ledlsim": "sim"}
# who may import whom (the firmware runs on the board: it imports none of the others)
ALLOWED = {"firmware": set(), "model": set(), "host": set(),
           "sim": {"model", "host", "firmware"}}  # sim runs the firmware under MicroPython


def _modules(side):
    return sorted(SIDES[side].rglob("*.py"))


def _imported_tops(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


@pytest.mark.parametrize("side", SIDES)
def test_imports_go_only_the_documented_ways(side):
    wrong = {f"{p.relative_to(REPO)} imports {top}"
             for p in _modules(side) for top in _imported_tops(p)
             if top in TOP and TOP[top] != side and TOP[top] not in ALLOWED[side]}
    assert not wrong, sorted(wrong)


@pytest.mark.parametrize("side", SIDES)
def test_no_module_is_past_400_lines(side):
    long = [f"{p.relative_to(REPO)}: {n}" for p in _modules(side)
            if (n := len(p.read_text().splitlines())) > 400]
    assert not long, long


def test_the_host_imports_and_runs_without_the_simulator():
    # every host module imports with the simulator and the flight model unavailable
    names = [".".join(p.relative_to(REPO / "host").with_suffix("").parts)
             for p in _modules("host") if p.name != "__main__.py"]
    names = [n.removesuffix(".__init__") for n in names]
    code = ("import sys\nsys.modules['ledlsim'] = None\nsys.modules['ledlmodel'] = None\n"
            "import importlib\nfor n in %r:\n    importlib.import_module(n)\n"
            "from ledl.cli import cli\n"
            "from click.testing import CliRunner\n"
            "r = CliRunner().invoke(cli, ['--help'])\n"
            "assert r.exit_code == 0, r.output\n"
            "assert 'download' in r.output\n" % names)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_the_simulator_is_a_command_of_ledl_through_its_entry_point():
    from click.testing import CliRunner

    from ledl.cli import cli

    assert "sim" in cli.list_commands(None)
    result = CliRunner().invoke(cli, ["sim", "--help"])
    assert result.exit_code == 0 and "--scenario" in result.output
