"""The `ledl estimate` job: read flights, pick manoeuvres, fit, format, save."""
from dataclasses import dataclass, field
import os
from pathlib import Path
import shutil
import tempfile
import tomllib

from . import EstimateError
from . import flight as fl
from . import model as m
from . import problem as pb
from . import results


@dataclass(frozen=True)
class Request:
    kind: str = "lag"
    compare: bool = False
    numbers: tuple = ()
    window: tuple = None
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
    estimates: dict               # model -> problem.Estimate
    data: dict                    # model -> JSON-able dict
    text: str


def _toml(path):
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise EstimateError(f"{path}: not valid TOML ({e})") from None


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
    try:
        return ac.replace(**{k: (bool(v) if k == "powered" else float(v))
                             for k, v in data.items()})
    except (TypeError, ValueError):
        raise EstimateError(f"{path}: aircraft constants must be numbers") from None


def _free_set(req, kind, priors_toml):
    free = req.free or priors_toml.get("free") or list(m.FREE[kind])
    free = set(free) | set(req.also)
    free -= set(req.fix)
    return free


def run(paths, req):
    ac = aircraft(req.aircraft_file)
    ptoml = _toml(req.priors_file) if req.priors_file else {}
    priors = {k: float(v) for k, v in ptoml.get("priors", ptoml).items()
              if k not in ("free",) and not isinstance(v, (list, dict))}
    priors.update(req.priors)
    known = set(m.AERO) | {f"bias_{o}" for o in m.OUTPUTS}
    asked = set(priors) | set(req.free or ()) | set(req.also) | set(req.fix) \
        | set(ptoml.get("free", ()))
    if asked - known:
        raise EstimateError(f"unknown parameter(s): {', '.join(sorted(asked - known))}; "
                            f"known: {', '.join(sorted(known))}")
    segs, outputs = [], None
    for path in paths:
        flight = fl.load(path)
        wins = fl.windows(flight, req.numbers, req.window)
        if not wins:
            continue
        s, outs = pb.segments(flight, wins, ac, req.outputs, req.output_filter)
        if outputs is not None and outs != outputs:
            raise EstimateError(f"{path}: records outputs {', '.join(outs)}, the other "
                                f"flights {', '.join(outputs)}; choose --outputs")
        outputs = outs
        if len(paths) > 1:
            for seg in s:
                seg.label = f"{Path(path).stem} {seg.label}"
        segs += s
    if not segs:
        raise EstimateError("no manoeuvre to fit: no rudder doublet found (use --window "
                            "START:END or --manoeuvre N)")
    kinds = [req.kind] + ([k for k in m.MODELS if k != req.kind] if req.compare else [])
    estimates, data = {}, {}
    for kind in kinds:
        est = pb.estimate(segs, outputs, kind, ac, _free_set(req, kind, ptoml), priors,
                          req.output_filter)
        estimates[kind] = est
        data[kind] = results.to_dict(est, paths)
    order = [k for k in ("rigid", "lag") if k in data]
    text = results.table({k: data[k] for k in order})
    head = f"{len(segs)} manoeuvre(s): " + "; ".join(
        f"{s.label} {s.time[0]:.1f}-{s.time[-1]:.1f} s" for s in segs)
    return Done(estimates, data, head + "\n\n" + text)


def _atomic_add_group(path, data):
    """Add estimate/<model> groups to the flight file without risking its data: work on
    a copy, then replace the original in one rename."""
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


def save(done, paths, json_path=None, plot_path=None, save=True):
    """Write what was asked for; returns [(what, path)]."""
    written = []
    main = next(iter(done.data))
    single = len(paths) == 1
    if single:
        stem = f"{Path(paths[0]).with_suffix('')}-estimate-{main}"
    else:       # a joint fit: in the flights' common folder
        stem = str(Path(os.path.commonpath([str(Path(p).resolve().parent) for p in paths]))
                   / f"estimate-{main}")
    if json_path is None and save:
        json_path = f"{stem}.json"
    if json_path:
        results.write_json(done.data[main], json_path)
        written.append(("json", json_path))
    if plot_path is None and save:
        plot_path = f"{stem}.png"
    if plot_path:
        results.plot_fit(plot_path, {k: done.estimates[k] for k in ("rigid", "lag")
                                     if k in done.estimates},
                         title="measured (grey) and fitted outputs")
        written.append(("plot", plot_path))
    if save and single:
        _atomic_add_group(paths[0], done.data)
        written.append(("hdf5 group", f"{paths[0]}:/estimate/{'+'.join(done.data)}"))
    return written
