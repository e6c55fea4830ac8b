"""The test card (`OUT/testplan.toml`) and each test point's status, derived from the
manoeuvres flown and their verdicts -- never typed by hand.

A test point is an input (a manoeuvre type) flown in a condition, with how many usable
repeats are wanted and a priority. Conditions say what a flight must show: `powered`
(the pedalling line, measured), `speed` (the manoeuvre's trim airspeed band, m/s),
`launch` (towed/free, from the notes) and `tags` (`ledl tag`, e.g. liftwire = "short").

Status of a point, from the manoeuvres of its type flown in its condition:

    not flown           none
    complete            at least `repeats` judged estimation
    flown (awaiting)    some judged estimation, fewer than wanted
    to re-fly           none usable, and some judged refly (a fault: fly it again)
    qualitative only    none usable, all judged qualitative (a look, no estimate)
"""
import dataclasses
import tomllib
from pathlib import Path

from ..errors import FormatError

FILE_NAME = "testplan.toml"
NOT_FLOWN, AWAITING, COMPLETE = "not flown", "flown (awaiting)", "complete"
QUALITATIVE_ONLY, REFLY = "qualitative only", "to re-fly"
STATUSES = (COMPLETE, AWAITING, QUALITATIVE_ONLY, REFLY, NOT_FLOWN)
# Usable repeats wanted per point: three give a sample scatter to hold the bounds
# against (Morelli & Klein's check), the least that means anything.
REPEATS = 3
MPH = 0.44704                     # m/s
HALF_BAND = 1.0 * MPH             # the seed's speeds are to the nearest mph

# Seed Table 5: the flight test matrix. Columns (the first had the highest priority
# [seed III]); rows: the input, its manoeuvre type, the entry per column, the comment.
TABLE5_CONDITIONS = (
    ("towed", "Unpowered towed flights", dict(powered=False), 1),
    ("powered_15mph", "Powered flights 15 mph",
     dict(powered=True, speed=[round(15 * MPH - HALF_BAND, 2), round(15 * MPH + HALF_BAND, 2)]),
     2),
    ("powered_18mph", "Powered flights 18 mph",
     dict(powered=True, speed=[round(18 * MPH - HALF_BAND, 2), round(18 * MPH + HALF_BAND, 2)]),
     3),
    ("long_liftwire", "Long liftwire", dict(tags={"liftwire": "long"}), 4),
    ("short_liftwire", "Short liftwire", dict(tags={"liftwire": "short"}), 4),
)
TABLE5_INPUTS = (
    ("elevator_doublet", "Elevator doublet, Hz", ("2", "2", "2", None, "*"), "Good data"),
    ("rudder_doublet", "Rudder doublet, Hz", ("2", "2", "2", "*", None),
     "Poor roll axis gyro data"),
    ("aileron_doublet", "Aileron doublet, Hz", ("0.5", "0.5", "0.5", None, "*"),
     "Ailerons nonlinear"),
    ("elevator_sweep", "Elevator frequency sweep, Hz", ("0-3", "0-3", "0-3", None, "*"),
     "Good data"),
    ("rudder_sweep", "Rudder frequency sweep, Hz", ("0-3", "0-3", "0-3", "*", "*"),
     "Good data"),
    ("aileron_sweep", "Aileron frequency sweep, Hz", ("0-1", "0-1", "0-1", None, "*"),
     'Not used because of nonlinearities and "sticky" aileron hinges'),
    ("dutch_roll", "Dutch roll rudder/aileron doublet", ("1", "1", "1", None, "*"), "-"),
)


@dataclasses.dataclass(frozen=True)
class Condition:
    name: str
    label: str
    powered: bool = None
    speed: tuple = None           # (low, high) m/s
    launch: str = None
    tags: tuple = ()              # ((key, value), ...)
    priority: int = 1


@dataclasses.dataclass(frozen=True)
class Input:
    type: str
    label: str
    comment: str = ""


@dataclasses.dataclass(frozen=True)
class Point:
    input: str
    condition: str
    cell: str                     # Table 5's entry (the input's frequency, or *)
    repeats: int
    priority: int


@dataclasses.dataclass
class Plan:
    title: str
    conditions: list
    inputs: list
    points: list
    path: Path = None

    def condition(self, name):
        return next(c for c in self.conditions if c.name == name)


# --- writing and reading the card ----------------------------------------------------
def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + " }"
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def table5_text():
    """The seed's Table 5 as a test card (TOML, commented)."""
    lines = ['# ledl test card: test points = input x condition (docs/CAMPAIGN.md).',
             "# Status is derived from the manoeuvres flown and their verdicts; edit the",
             "# points, repeats and priorities, never a status. Seed Table 5 to start with.",
             "", f"title = {_toml('Light Eagle flight test matrix (seed Table 5)')}", ""]
    lines.append("# What a flight must show to count for a column: powered (the pedalling line"
                 ",\n# measured), speed (trim airspeed band, m/s), launch (towed | free, from "
                 "the\n# notes), tags (ledl tag FLIGHT KEY=VALUE). Priority 1 is flown first.")
    for name, label, req, prio in TABLE5_CONDITIONS:
        lines += ["", f"[conditions.{name}]", f"label = {_toml(label)}"]
        lines += [f"{k} = {_toml(v)}" for k, v in req.items()]
        lines.append(f"priority = {prio}")
    lines += ["", "# Each input: its manoeuvre type, the points (condition = Table 5's entry,",
              "# or { cell = ..., repeats = N, priority = P } to differ), usable repeats "
              "wanted."]
    for kind, label, cells, comment in TABLE5_INPUTS:
        points = {c[0]: cell for c, cell in zip(TABLE5_CONDITIONS, cells) if cell}
        lines += ["", "[[inputs]]", f"type = {_toml(kind)}", f"label = {_toml(label)}",
                  f"comment = {_toml(comment)}", f"repeats = {REPEATS}",
                  f"points = {_toml(points)}"]
    return "\n".join(lines) + "\n"


def _fail(path, why):
    raise FormatError(f"{path}: {why}")


def _condition(path, name, raw):
    if not isinstance(raw, dict):
        _fail(path, f"conditions.{name} must be a table")
    speed = raw.get("speed")
    if speed is not None and (not isinstance(speed, list) or len(speed) != 2
                              or not all(isinstance(x, (int, float)) for x in speed)
                              or speed[0] >= speed[1]):
        _fail(path, f"conditions.{name}.speed must be [low, high] in m/s")
    powered = raw.get("powered")
    if powered is not None and not isinstance(powered, bool):
        _fail(path, f"conditions.{name}.powered must be true or false")
    tags = raw.get("tags", {})
    if not isinstance(tags, dict):
        _fail(path, f"conditions.{name}.tags must be a table of KEY = VALUE")
    return Condition(name, str(raw.get("label", name)), powered,
                     tuple(speed) if speed else None, raw.get("launch"),
                     tuple(sorted((str(k), str(v)) for k, v in tags.items())),
                     int(raw.get("priority", 1)))


def parse(text, path="testplan.toml"):
    """The Plan of a test card's text; FormatError (one line) when it is not one."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        _fail(path, f"not TOML ({exc})")
    conds = [_condition(path, n, c) for n, c in (raw.get("conditions") or {}).items()]
    if not conds:
        _fail(path, "no [conditions.NAME] tables")
    names = {c.name: c for c in conds}
    inputs, points = [], []
    for i, item in enumerate(raw.get("inputs") or []):
        kind = item.get("type") if isinstance(item, dict) else None
        if not isinstance(kind, str) or not kind:
            _fail(path, f"inputs[{i}] needs a type (a manoeuvre type, e.g. rudder_doublet)")
        inputs.append(Input(kind, str(item.get("label", kind)), str(item.get("comment", ""))))
        repeats = item.get("repeats", REPEATS)
        for cname, spec in (item.get("points") or {}).items():
            if cname not in names:
                _fail(path, f"inputs[{i}] ({kind}): no condition named {cname!r}")
            spec = spec if isinstance(spec, dict) else {"cell": spec}
            n = spec.get("repeats", repeats)
            if not isinstance(n, int) or n < 1:
                _fail(path, f"inputs[{i}] ({kind}): repeats must be a whole number >= 1")
            points.append(Point(kind, cname, str(spec.get("cell", "*")), n,
                                int(spec.get("priority", names[cname].priority))))
    if not points:
        _fail(path, "no test points (inputs with points)")
    return Plan(str(raw.get("title", "test card")), conds, inputs, points, Path(path))


def load(root):
    """The Plan of OUT/testplan.toml, or None when there is none."""
    path = Path(root) / FILE_NAME
    if not path.exists():
        return None
    return parse(path.read_text(encoding="utf-8"), path)


def default_plan():
    return parse(table5_text(), "seed Table 5")


# --- status --------------------------------------------------------------------------
def matches(cond, flight, manoeuvre_speed):
    """Whether a manoeuvre (of a flight: a row dict of the catalogue) was flown in cond."""
    powered = flight.get("powered")
    if powered is None and flight.get("launch") == "towed":
        powered = 0                   # the notes say towed: gliding after the release
    if cond.powered is not None and (powered is None or bool(powered) != cond.powered):
        return False
    if cond.speed is not None:
        v = manoeuvre_speed if manoeuvre_speed is not None else flight.get("trim_speed")
        if v is None or not cond.speed[0] <= v <= cond.speed[1]:
            return False
    if cond.launch is not None and flight.get("launch") != cond.launch:
        return False
    tags = flight.get("tag_dict") or {}
    return all(tags.get(k) == v for k, v in cond.tags)


@dataclasses.dataclass
class Coverage:
    point: Point
    status: str
    manoeuvres: list              # the manoeuvre dicts behind it

    def count(self, verdict):
        return sum(m["verdict"] == verdict for m in self.manoeuvres)


def status_of(verdicts, repeats):
    """A point's status from the verdicts of its manoeuvres."""
    usable = sum(v == "estimation" for v in verdicts)
    if not verdicts:
        return NOT_FLOWN
    if usable >= repeats:
        return COMPLETE
    if usable:
        return AWAITING
    return REFLY if "refly" in verdicts else QUALITATIVE_ONLY


def coverage(plan, manoeuvres, flights):
    """[Coverage] per point; manoeuvres: dicts with flight, type, verdict, trim_speed;
    flights: {flight key: flight dict (with tag_dict)}."""
    out = []
    for p in plan.points:
        cond = plan.condition(p.condition)
        ms = [m for m in manoeuvres if m["type"] == p.input
              and matches(cond, flights[m["flight"]], m.get("trim_speed"))]
        out.append(Coverage(p, status_of([m["verdict"] for m in ms], p.repeats), ms))
    return out
