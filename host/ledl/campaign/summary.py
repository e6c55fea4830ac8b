"""What the catalogue says about the campaign, as plain data: flights, manoeuvres, the
test card's coverage and the roll-up of the estimates (`ledl campaign`, `ledl find`).

    s = summarise(db, plan, model="lag")
    s.to_json()    {flights, manoeuvres, coverage, derivatives, refly, skipped, ...}
"""
import dataclasses
import json

from . import testplan

MANOEUVRE_COLUMNS = ("flight", "number", "type", "start", "end", "inputs", "verdict",
                     "reasons", "trim_speed")


def _rows(db, sql, args=()):
    cur = db.execute(sql, args)
    names = [d[0] for d in cur.description]
    return [dict(zip(names, r)) for r in cur.fetchall()]


def flights(db):
    """{flight key: row dict with `tag_dict`}, in key order."""
    out = {}
    for r in _rows(db, "SELECT * FROM flights ORDER BY flight"):
        r["tag_dict"] = json.loads(r.get("tags") or "{}")
        out[r["flight"]] = r
    return out


def find(db, type_=None, verdict=None, speed=None, tags=None):
    """Manoeuvres (dicts, flight then number order) of a type and verdict, whose trim
    speed (the manoeuvre's, else its flight's) lies in speed=(lo, hi), on flights with
    every tag of tags={key: value}."""
    where, args = [], []
    if type_:
        where.append("m.type = ?")
        args.append(type_)
    if verdict:
        where.append("m.verdict = ?")
        args.append(verdict)
    if speed:
        where.append("COALESCE(m.trim_speed, f.trim_speed) BETWEEN ? AND ?")
        args += list(speed)
    for k, v in sorted((tags or {}).items()):
        where.append("EXISTS (SELECT 1 FROM tags t WHERE t.flight = m.flight AND t.key = ? "
                     "AND t.value = ?)")
        args += [k, v]
    sql = ("SELECT m.flight, m.number, m.type, m.start, m.\"end\", m.inputs, m.verdict, "
           "m.reasons, COALESCE(m.trim_speed, f.trim_speed) AS trim_speed, f.logger_id, "
           "f.number AS flight_number, f.start_time, f.powered, f.tags "
           "FROM manoeuvres m JOIN flights f ON f.flight = m.flight")
    if where:
        sql += " WHERE " + " AND ".join(where)
    return _rows(db, sql + " ORDER BY m.flight, m.number", args)


def estimates(db, model):
    """The estimate rows of one model kind ("lag", "rigid") on every axis: the lateral
    result is saved under the kind, the others under "<axis>-<kind>"
    (analysis/estimate/results.result_key; not imported: the estimator's package costs
    1.5 s, most of `ledl campaign`); their parameter names differ."""
    return _rows(db, "SELECT * FROM estimates WHERE model = ? OR model LIKE '%-' || ? "
                     "ORDER BY flight, parameter", (model, model))


def models(db):
    return [r[0] for r in db.execute("SELECT DISTINCT model FROM estimates ORDER BY model")]


def skipped(db):
    return _rows(db, "SELECT path, problem FROM provenance WHERE problem IS NOT NULL "
                     "ORDER BY path")


@dataclasses.dataclass
class Summary:
    plan: object
    flights: dict
    manoeuvres: list
    coverage: list
    model: str
    derivatives: list
    skipped: list

    def refly(self):
        """Points to fly again, priority first: those to re-fly, then those awaiting."""
        pts = [c for c in self.coverage if c.status in (testplan.REFLY, testplan.AWAITING)]
        return sorted(pts, key=lambda c: (c.point.priority, c.status != testplan.REFLY,
                                          c.point.input, c.point.condition))

    def counts(self):
        out = {s: 0 for s in testplan.STATUSES}
        for c in self.coverage:
            out[c.status] += 1
        return out

    def to_json(self):
        return {
            "plan": str(self.plan.path) if self.plan.path else None,
            "flights": [{k: v for k, v in f.items() if k not in ("tags", "tag_dict")}
                        | {"tags": f["tag_dict"]} for f in self.flights.values()],
            "manoeuvres": [{k: m[k] for k in MANOEUVRE_COLUMNS} for m in self.manoeuvres],
            "coverage": [_coverage_dict(c) for c in self.coverage],
            "status_counts": self.counts(),
            "model": self.model,
            "derivatives": {d.name: d.to_dict() for d in self.derivatives},
            "refly": [_coverage_dict(c) for c in self.refly()],
            "skipped": self.skipped,
        }


def _coverage_dict(c):
    p = c.point
    return dict(input=p.input, condition=p.condition, cell=p.cell, repeats=p.repeats,
                priority=p.priority, status=c.status,
                estimation=c.count("estimation"), qualitative=c.count("qualitative"),
                refly=c.count("refly"),
                manoeuvres=[dict(flight=m["flight"], number=m["number"], verdict=m["verdict"],
                                 reasons=m["reasons"]) for m in c.manoeuvres])


def summarise(db, plan, model="lag"):
    from . import rollup

    fl = flights(db)
    ms = find(db)
    return Summary(plan, fl, ms, testplan.coverage(plan, ms, fl), model,
                   rollup.derivatives(estimates(db, model)), skipped(db))
