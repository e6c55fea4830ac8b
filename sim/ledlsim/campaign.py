"""A campaign to test with (issue 24): many flights on one logger's memory, each flown at
its own trim speed, powered or gliding, in its own mount, each with its own truth file.

    from ledlsim.campaign import FlightSpec, fly, matrix, download

    flights = matrix(speeds=(6.7, 7.8, 8.9), powered=(False, True))   # Table 5's columns
    done = fly("memory.bin", flights, "truth/")      # records them; truth/truth-NNN.h5
    folder = download("memory.bin", "OUT/")          # OUT/<logger-id>/flight-NNN.h5

Each flight is one `SimLogger` run on the same memory (the firmware records it in
simulated time, then stops), exactly what repeated `ledl sim --memory M --flight S
--param airframe.speed=V --truth T` runs do; flight numbers follow the logger's. The
manifest `truth/campaign.json` lists every flight flown into that folder: number, start
time, scenario, seed, speed, powered, mount, overrides and truth file, so a test can pair
each downloaded flight-NNN.h5 with its truth (`manifest(truth_dir)`). The truth is for
checking only; the host never reads it.

    python -m ledlsim.campaign --memory M --truth-dir D [--scenario day] [--speeds ...]
        [--powered both] [--seeds 1] [--download OUT]
"""

import argparse
from dataclasses import asdict, dataclass, field
import json
import os
from pathlib import Path
import subprocess
import sys

from ledlmodel import rig
from ledlmodel.scenarios import CALIBRATION, plan
from ledlsim.server import SimLogger
from ledlsim.signals import DEFAULT_LOGGER_ID

START = 1765612800.0            # 2025-12-13 08:00 UTC: a calm morning on the lakebed
GAP_S = 900.0                   # a flight every quarter of an hour (seed: land, download,
#                                 turn around, fly again)
CAPACITY_S = 37 * 60            # flight seconds one memory surely holds (docs/NOTES.md:
#                                 37.5 minutes in the worst scenario, 41 on average);
#                                 more and the ring would overwrite the first flights
MANIFEST = "campaign.json"


@dataclass(frozen=True)
class FlightSpec:
    """One flight of the campaign: the scenario flown, at which trim speed, powered
    (pedalling) or not (None: the scenario's own condition, a glide after the tow for all
    but powered-cruise), in which mount (None: the scenario's own), and any further
    flight-model overrides by truth-file name (`--param`)."""
    scenario: str = "day"
    speed: float = 7.8
    powered: bool = None
    seed: int = 0
    seconds: float = None            # None: the scenario's own length
    axes: str = None
    params: dict = field(default_factory=dict)

    def overrides(self):
        out = {"airframe.speed": self.speed, **self.params}
        if self.powered is not None:
            out["pilot.powered"] = self.powered
        return out

    def length(self):
        if self.seconds is not None:
            return float(self.seconds)
        if self.scenario == CALIBRATION:          # the rig's run records itself
            return float(rig.SECONDS)
        return float(plan(self.scenario).seconds)


@dataclass(frozen=True)
class CampaignFlight:
    number: int                      # the logger's flight number on a fresh memory
    start_time: float
    truth: str
    spec: FlightSpec


def matrix(scenarios=("day",), speeds=(6.7, 7.8, 8.9), powered=(False, True), seeds=(0,),
           **kw):
    """The flights of a test matrix (seed Table 5: towed-and-released glides and powered
    flight at 15 and 18 mph and between), every combination, seeds varying fastest."""
    return [FlightSpec(scenario=s, speed=v, powered=p, seed=seed, **kw)
            for s in scenarios for p in powered for v in speeds for seed in seeds]


def manifest(truth_dir):
    """The flights flown so far into a truth folder, as CampaignFlights (number order)."""
    path = Path(truth_dir) / MANIFEST
    if not path.exists():
        return []
    rows = json.loads(path.read_text())["flights"]
    return [CampaignFlight(r["number"], r["start_time"], r["truth"], FlightSpec(**r["spec"]))
            for r in rows]


def fly(memory, flights, truth_dir, logger_id=None, start_time=START, gap_s=GAP_S):
    """Record the flights one after the other on one memory, each with its truth file in
    truth_dir; returns the CampaignFlights flown (the manifest gains them). A memory
    already flown into from this truth_dir continues its numbering and its clock."""
    truth_dir = Path(truth_dir)
    truth_dir.mkdir(parents=True, exist_ok=True)
    done = manifest(truth_dir)
    if done and not Path(memory).exists():
        raise ValueError(f"{truth_dir / MANIFEST} lists flights but {memory} does not exist")
    total = sum(spec.length() for spec in flights)
    if total > CAPACITY_S:
        raise ValueError(f"{total / 60:.0f} minutes of flights do not fit one memory "
                         f"(~{CAPACITY_S // 60} min): download between, or use more loggers")
    number = done[-1].number if done else 0
    when = done[-1].start_time + gap_s if done else float(start_time)
    new = []
    for spec in flights:
        number += 1
        truth = truth_dir / f"truth-{number:03d}.h5"
        with SimLogger(baud=0, flights=[spec.length()], memory=memory,
                       scenario=spec.scenario, seed=spec.seed, start_time=when,
                       logger_id=logger_id, truth=truth, params=spec.overrides().items(),
                       axes=spec.axes):
            pass                      # the flight is recorded before the logger serves
        new.append(CampaignFlight(number, when, str(truth), spec))
        when += gap_s
    _write_manifest(truth_dir, done + new)
    return new


def _write_manifest(truth_dir, flights):
    rows = [{"number": f.number, "start_time": f.start_time, "truth": f.truth,
             "spec": asdict(f.spec)} for f in flights]
    path = Path(truth_dir) / MANIFEST
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps({"flights": rows}, indent=1) + "\n")
    os.replace(tmp, path)


def download(memory, out, logger_id=None, report=False, ledl=None):
    """Download a campaign's memory as a user would (`ledl download`, unpaced line) into
    OUT; returns the logger's folder OUT/<logger-id>. report: also the debrief pack."""
    ledl = ledl or str(Path(sys.executable).with_name("ledl"))
    with SimLogger(baud=0, memory=memory, logger_id=logger_id) as sim:
        cmd = [ledl, "download", "--port", sim.port, "--out", str(out)]
        run = subprocess.run(cmd + ([] if report else ["--no-report"]),
                             capture_output=True, text=True, timeout=600)
    if run.returncode != 0:
        raise RuntimeError(f"ledl download failed ({run.returncode}): {run.stderr.strip()}")
    return Path(out) / str(DEFAULT_LOGGER_ID if logger_id is None else logger_id)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m ledlsim.campaign",
                                description="Fly a test matrix onto one logger's memory.")
    p.add_argument("--memory", required=True)
    p.add_argument("--truth-dir", required=True)
    p.add_argument("--scenario", action="append", help="repeatable (default: day)")
    p.add_argument("--speeds", default="6.7,7.8,8.9", help="trim speeds, m/s")
    p.add_argument("--powered", choices=("both", "yes", "no"), default="both")
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--logger-id", type=int)
    p.add_argument("--download", metavar="OUT", help="then download it into OUT")
    args = p.parse_args(argv)
    powered = {"both": (False, True), "yes": (True,), "no": (False,)}[args.powered]
    try:
        specs = matrix(tuple(args.scenario or ("day",)),
                       tuple(float(v) for v in args.speeds.split(",")), powered,
                       tuple(range(args.seeds)))
        for f in fly(args.memory, specs, args.truth_dir, logger_id=args.logger_id):
            print(f"flight {f.number}: {f.spec.scenario} at {f.spec.speed} m/s"
                  f"{' powered' if f.spec.powered else ''} -> {f.truth}")
        if args.download:
            print(download(args.memory, args.download, logger_id=args.logger_id))
    except (ValueError, KeyError, RuntimeError) as e:
        print(f"ledlsim.campaign: {e.args[0] if isinstance(e, KeyError) else e}",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
