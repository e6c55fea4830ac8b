"""The `ledl estimate` job: check the request, read flights, pick manoeuvres, fit each
axis they excite, format, save."""
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
import shutil
import tempfile
import tomllib

from . import AXES, EstimateError
from . import estimator
from . import flight as fl
from . import model as m
from . import problem as pb
from . import plots, results


# the rate gyro an axis's manoeuvres are not fitted without, unless asked for: the
# seed's gyros rotate between the lateral and the longitudinal mount per flight
REQUIRED_GYRO = {"lateral": "r", "longitudinal": "q"}
GYRO_NAMES = {"r": "yaw-rate", "q": "pitch-rate"}


@dataclass(frozen=True)
class Request:
    kind: str = "lag"
    compare: bool = False
    numbers: tuple = ()           # manoeuvres as the report numbers them, from 1
    window: tuple = None
    axis: str = None              # None: every axis the manoeuvres excite
    method: str = "auto"
    free: list = None
    also: list = field(default_factory=list)
    fix: list = field(default_factory=list)
    priors: dict = field(default_factory=dict)
    priors_file: str = None
    aircraft_file: str = None
    outputs: list = None
    output_filter: str = "auto"


@dataclass
class Done:
    estimates: dict               # result key -> problem.Estimate
    data: dict                    # result key -> JSON-able dict
    text: str
    main: list = field(default_factory=list)   # the asked-for model's key, per axis

    @property
    def converged(self):
        return all(d["converged"] for d in self.data.values())


def _toml(path):
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise EstimateError(f"{path}: not valid TOML ({e})") from None
    except (OSError, UnicodeDecodeError) as e:
        raise EstimateError(f"{path}: cannot be read ({e})") from None


def aircraft(path=None):
    ac = m.Aircraft()
    if path is None:
        return ac
    data = _toml(path)
    data = data.get("aircraft", data)
    known = set(ac.__dataclass_fields__)
    bad = sorted(set(data) - known)
    if bad:
        raise EstimateError(f"{path}: unknown aircraft constant(s) {', '.join(bad)}; "
                            f"known: {', '.join(sorted(known))}")
    values = {}
    for k, v in data.items():
        if k == "powered":
            if not isinstance(v, bool):
                raise EstimateError(f"{path}: powered = true or false, not {v!r}")
            values[k] = v
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            raise EstimateError(f"{path}: {k} must be a number, not {v!r}")
        else:
            values[k] = float(v)
    ac = ac.replace(**values)
    wrong = ac.problems()
    if wrong:
        raise EstimateError(f"{path}: {'; '.join(wrong)}")
    return ac


def _check_prior(name, value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise EstimateError(f"{where}: {name} must be a number, not {value!r}")
    if not math.isfinite(value):
        raise EstimateError(f"{where}: {name} = {value}: a prior must be a finite number")
    if any(name in a.LAGS for a in AXES.values()) and value < 0:
        raise EstimateError(f"{where}: {name} = {value:g}: a lag cannot be negative")


def _priors(req):
    ptoml = _toml(req.priors_file) if req.priors_file else {}
    table = ptoml.get("priors", ptoml)
    if not isinstance(table, dict):
        raise EstimateError(f"{req.priors_file}: priors must be NAME = VALUE lines")
    priors = {}
    for k, v in table.items():
        if k == "free":
            continue
        _check_prior(k, v, req.priors_file)
        priors[k] = float(v)
    for k, v in req.priors.items():
        _check_prior(k, v, "--prior")
        priors[k] = float(v)
    free_file = ptoml.get("free", ())
    if not isinstance(free_file, (list, tuple)) or \
            not all(isinstance(n, str) for n in free_file):
        raise EstimateError(f"{req.priors_file}: free = [\"NAME\", ...]")
    return priors, list(free_file)


def _known(axis):
    return set(axis.AERO) | {f"bias_{o}" for o in axis.OUTPUTS}


def _for_axis(names, axis):
    """The names that belong to this axis (a request may name both axes' parameters)."""
    return [n for n in names if n in _known(axis)]


def run(paths, req):
    ac = aircraft(req.aircraft_file)
    priors, free_file = _priors(req)
    if req.axis is not None and req.axis not in AXES:
        raise EstimateError(f"unknown axis {req.axis!r} ({', '.join(AXES)})")
    if req.method not in estimator.METHODS:
        raise EstimateError(f"unknown method {req.method!r} "
                            f"({', '.join(estimator.METHODS)})")
    known = set().union(*(_known(a) for a in AXES.values()))
    asked = set(priors) | set(req.free or ()) | set(req.also) | set(req.fix) \
        | set(free_file)
    if asked - known:
        raise EstimateError(f"unknown parameter(s): {', '.join(sorted(asked - known))}; "
                            f"known: {', '.join(sorted(known))}")
    by_axis = {}                  # axis -> (segments, outputs, active inputs)
    skipped = []
    for path in paths:
        flight = fl.load(path)
        wins = fl.windows(flight, req.numbers, req.window, req.axis)
        if not wins and not req.numbers and req.window is None:
            out = fl.judged_out(flight, req.axis)
            if out:
                skipped.append(f"{Path(path).name}: no doublet judged usable for "
                               f"estimation ({', '.join(out)}; --manoeuvre N fits one "
                               "anyway)")
        for name in AXES:
            mine = [(w.label, w.start, w.end) for w in wins if w.axis == name]
            if not mine:
                continue
            gyro = REQUIRED_GYRO[name]
            if req.axis is None and gyro not in flight.signals:
                skipped.append(f"{Path(path).name}: {len(mine)} {name} manoeuvre(s) not "
                               f"fitted: no {GYRO_NAMES[gyro]} gyro (the mount was for the "
                               f"other axis; --axis {name} fits them anyway)")
                continue
            axis = AXES[name]
            moved = {c for w in wins if w.axis == name
                     for c in fl.moved(flight, w.start, w.end)}
            before = by_axis.get(name, ([], None, set()))[2]
            segs, outs = pb.segments(flight, mine, ac, axis, req.outputs, req.output_filter,
                                     [c for c in axis.INPUTS if c in moved | before])
            old = by_axis.get(name)
            if old is not None and old[1] != outs:
                raise EstimateError(f"{path}: records {name} outputs {', '.join(outs)}, "
                                    f"the other flights {', '.join(old[1])}; "
                                    "choose --outputs")
            if len(paths) > 1:
                for seg in segs:
                    seg.label = f"{Path(path).stem} {seg.label}"
            prev = old or ([], outs, set())
            by_axis[name] = (prev[0] + segs, outs, prev[2] | moved)
    if not by_axis:
        raise EstimateError("no manoeuvre to fit: " + ("; ".join(skipped) if skipped else
                            "no doublet found (use --window START:END or --manoeuvre N)"))
    estimates, data, main = {}, {}, []
    for name, (segs, outs, moved) in by_axis.items():
        axis = AXES[name]
        active = [c for c in axis.INPUTS if c in moved]
        kinds = [req.kind] + ([k for k in axis.MODELS if k != req.kind]
                              if req.compare else [])
        method, why = req.method, None
        for kind in kinds:         # --compare: the other model by the same method
            free = _free_set(req, axis, kind, free_file, active)
            est = estimator.estimate(segs, outs, axis, kind, ac, free,
                                     {k: v for k, v in priors.items()
                                      if k in _known(axis)},
                                     req.output_filter, method, active,
                                     outputs_given=req.outputs is not None,
                                     filter_adds=_filter_adds(req, axis, free_file))
            if why is None:
                method, why = est.method, f"as the {kind} model: {est.method_reason}"
            else:
                est.method_reason = why
            key = results.result_key(name, kind)
            estimates[key] = est
            data[key] = results.to_dict(est, paths)
            if kind == req.kind:
                main.append(key)
    text = results.table({k: data[k] for k in _ordered(data)})
    head = "\n".join(f"{name}: {len(segs)} manoeuvre(s): " + "; ".join(
        f"{s.label} {s.time[0]:.1f}-{s.time[-1]:.1f} s" for s in segs)
        for name, (segs, _, _) in by_axis.items())
    head += "".join(f"\n{s}" for s in skipped)
    return Done(estimates, data, head + "\n\n" + text, main)


def _ordered(data):
    """Rigid before lag within an axis, as Table 6."""
    rank = {"rigid": 0, "lag": 1}
    return sorted(data, key=lambda k: (list(AXES).index(data[k]["axis"]),
                                       rank.get(data[k]["model"], 2)))


def _filter_adds(req, axis, free_file):
    """What filter error adds to the default set (none to a set asked for)."""
    if req.free or free_file:
        return ()
    return tuple(n for n in getattr(axis, "FEM_ADDS", ()) if n not in req.fix)


def _free_set(req, axis, kind, free_file, active):
    if req.free or free_file:
        free = set(_for_axis(req.free or free_file, axis))
    else:
        free = set(axis.free_set(kind, active))
    free |= set(_for_axis(req.also, axis))
    free -= set(req.fix)
    return free


def _atomic_add_group(path, data):
    """Add estimate/<key> groups to the flight file without risking its data: work on a
    copy, then replace the original in one rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        shutil.copy2(path, tmp)
        results.write_hdf5(tmp, data)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _beside(path, axis, first):
    """--json/--plot FILE: the first axis's result in FILE, the others beside it."""
    if first:
        return str(path)
    p = Path(path)
    return str(p.with_name(f"{p.stem}-{axis}{p.suffix}"))


def save(done, paths, json_path=None, plot_path=None, save=True):
    """Write what was asked for; returns [(what, path)]. A fit that did not converge
    is not stored in the flight file (its JSON and plot are written, saying so). The
    targets were checked by the command (store/guard.py: never over an input)."""
    written = []
    single = len(paths) == 1
    if single:
        base = str(Path(paths[0]).with_suffix("")) + "-estimate"
    else:       # a joint fit: in the flights' common folder
        base = str(Path(os.path.commonpath([str(Path(p).resolve().parent)
                                             for p in paths])) / "estimate")
    for n, key in enumerate(done.main):
        data = done.data[key]
        stem = f"{base}-{key}"
        jp = _beside(json_path, data["axis"], n == 0) if json_path else \
            (f"{stem}.json" if save else None)
        if jp:
            results.write_json(data, jp)
            written.append(("json", jp))
        pp = _beside(plot_path, data["axis"], n == 0) if plot_path else \
            (f"{stem}.png" if save else None)
        if pp:
            ests = {k: done.estimates[k] for k in _ordered(done.data)
                    if done.data[k]["axis"] == data["axis"]}
            still = data["method"] == "output-error"
            plots.plot_fit(pp, ests, title=f"{data['axis']}, {data['method']}: "
                           "measured (grey) and the fitted model's own response" +
                           ("" if still else " (without the gusts the measurement has)"))
            written.append(("plot", pp))
    if save and single and done.converged:
        _atomic_add_group(paths[0], done.data)
        written.append(("hdf5 group", f"{paths[0]}:/estimate/{'+'.join(done.data)}"))
    return written
