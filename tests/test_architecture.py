"""The shape docs/ARCHITECTURE.md promises: which way imports go (between the programs,
between the host's layers and between analysis's rooms), no import circles, module sizes,
the host running without the simulator."""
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


# The host's layers and rooms: a module of the key may import modules of these groups only
# (and its own group). A group is the longest prefix of a dotted name listed here.
HOST_RULES = {
    "ledl.errors": {"ledl.formats"},
    "ledl.formats": set(),
    "ledl.vocab": set(),
    "ledl.link": {"ledl.errors", "ledl.formats", "ledl.vocab"},
    "ledl.store": {"ledl.errors", "ledl.formats", "ledl.vocab"},
    "ledl.transfer": {"ledl.link", "ledl.store", "ledl.errors", "ledl.formats", "ledl.vocab"},
    "ledl.analysis.flightdata": {"ledl.errors", "ledl.formats", "ledl.vocab"},
    "ledl.analysis.figures": {"ledl.store", "ledl.errors"},
    "ledl.analysis.calibration": {"ledl.analysis.flightdata", "ledl.analysis.figures",
                                  "ledl.store", "ledl.errors", "ledl.formats", "ledl.vocab"},
    "ledl.analysis.manoeuvres": {"ledl.analysis.flightdata", "ledl.analysis.figures",
                                 "ledl.errors", "ledl.formats", "ledl.vocab"},
    "ledl.analysis.estimate": {"ledl.analysis.flightdata", "ledl.analysis.figures",
                               "ledl.analysis.manoeuvres", "ledl.store", "ledl.errors",
                               "ledl.formats", "ledl.vocab"},
    "ledl.analysis.frequency": {"ledl.analysis.flightdata", "ledl.analysis.figures",
                                "ledl.analysis.manoeuvres", "ledl.store", "ledl.errors",
                                "ledl.formats", "ledl.vocab"},
    "ledl.analysis.debrief": {"ledl.analysis", "ledl.store", "ledl.errors", "ledl.formats",
                              "ledl.vocab"},
    "ledl.campaign": {"ledl.analysis", "ledl.store", "ledl.errors", "ledl.formats",
                      "ledl.vocab"},
    "ledl.live": {"ledl.link", "ledl.analysis", "ledl.errors", "ledl.formats", "ledl.vocab",
                  "ledl.store"},
    "ledl.cli": {"ledl"},
}


def _host_modules():
    """{dotted name: path} of every host module (packages by their own name)."""
    out = {}
    for p in _modules("host"):
        parts = p.relative_to(REPO / "host").with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _host_imports(name, path, known):
    """Host modules that `name` imports (relative imports resolved; `from pkg import mod`
    counted as the module), function-level imports included."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([node.module] if node.module else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base
                       for a in node.names]
        else:
            continue
        found |= {t for t in targets if t in known and t != name}
    return found


def _group(name):
    return max((g for g in HOST_RULES if name == g or name.startswith(g + ".")),
               key=len, default=None)


def test_host_layers_and_rooms_import_only_downwards():
    known = _host_modules()
    wrong = []
    for name, path in known.items():
        group = _group(name)
        if group is None:
            continue
        allowed = HOST_RULES[group] | {group}
        for dep in _host_imports(name, path, known):
            if dep in ("ledl", "ledl.analysis") or dep.startswith(group + ".") or dep == group:
                continue
            if not any(dep == a or dep.startswith(a + ".") for a in allowed):
                wrong.append(f"{name} ({group}) imports {dep}")
    assert not wrong, sorted(wrong)


def _cycles(graph):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _side_graph(side):
    """Module import graph of one side, packages' own __init__ left out (a package that
    re-exports its modules is not a circle)."""
    root = SIDES[side]
    top = root.name
    mods = {}
    for p in _modules(side):
        if p.name == "__init__.py":
            continue
        mods[".".join((top,) + p.relative_to(root).with_suffix("").parts)] = p
    known = set(mods) | {".".join((top,) + p.relative_to(root).parent.parts)
                         for p in _modules(side) if p.name == "__init__.py"}
    return {n: {d for d in _host_imports(n, p, known) if d in mods} for n, p in mods.items()}


@pytest.mark.parametrize("side", SIDES)
def test_no_import_circles(side):
    assert _cycles(_side_graph(side)) == []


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
