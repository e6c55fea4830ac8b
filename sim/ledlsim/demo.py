"""The demo: a simulated test-card flight downloaded at 9600 baud, summarised and
turned into the evening debrief pack.

    python -m ledlsim.demo --out demo-out

First the logger's ground calibration: the rig's calibration run (`--scenario
calibration`, fast-forwarded) is downloaded into a scratch folder and fitted with
`ledl calibrate ... --sheet`, which writes OUT/<logger-id>/calibration.toml. Then a
simulated logger that has recorded the flight model's `day` scenario (eight manoeuvres
with the pilot's event marks, 310 s), runs `ledl download --port <pty> --out OUT`
against it at true 9600-baud speed (with the progress bar), which applies that
calibration, prints where the outputs are and the minimum, mean and maximum of every
channel of every flight in engineering units, read back from the HDF5 files, fits the
preliminary stability derivatives (`ledl estimate --compare`), then runs `ledl report` on
the logger's folder and says where to open it.
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ledlsim.server import SimLogger

def run_ledl(*args):
    """Run the host's `ledl` console script (installed beside this Python) in a child
    process, as a user would; returns its exit code."""
    script = Path(sys.executable).with_name("ledl")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "ledl"]
    return subprocess.call([*command, *args])


def summarise(h5_path, out=None):
    """Print min/mean/max per channel of one flight file."""
    import h5py

    out = out or sys.stdout
    with h5py.File(h5_path, "r") as h5:
        n = len(h5["time"]) if "time" in h5 else None
        print(f"\n{h5_path}: flight {h5.attrs.get('flight', '?')}, "
              f"{h5.attrs.get('frames', n)} frames, start {h5.attrs.get('start_time', '?')}",
              file=out)
        print(f"  {'channel':<12}{'min':>8}{'mean':>10}{'max':>8}  units", file=out)
        for name, d in h5.items():
            if name == "time" or not hasattr(d, "shape") or d.shape != (n,) \
                    or name.endswith("_counts"):
                continue
            x = np.asarray(d[...], float)
            units = d.attrs.get("units", "")
            units = units.decode() if isinstance(units, bytes) else units
            print(f"  {name:<12}{np.nanmin(x):>8.1f}{np.nanmean(x):>10.2f}"
                  f"{np.nanmax(x):>8.1f}  {units}", file=out)


def calibrate(out, seed, start_time):
    """The ground calibration run on the rig, downloaded to a scratch folder and fitted:
    OUT/<logger-id>/calibration.toml (and the crew's sheet beside it)."""
    print("ground calibration: the rig holds each sensor at known values ...", flush=True)
    with tempfile.TemporaryDirectory(prefix="ledl-demo-") as scratch:
        sheet = Path(scratch) / "calibration-sheet.toml"
        with SimLogger(scenario="calibration", speed=40, seed=seed, sheet=sheet,
                       start_time=start_time) as sim:
            code = run_ledl("download", "--port", sim.port, "--out", scratch, "--no-report")
        flights = sorted(Path(scratch).rglob("flight-001.h5"))
        if code != 0 or not flights:
            print(f"ledl download of the calibration run failed (exit code {code})",
                  file=sys.stderr)
            return code or 1
        target = out / flights[0].parent.name
        target.mkdir(parents=True, exist_ok=True)
        (target / sheet.name).write_bytes(sheet.read_bytes())
        (target / "calibration.toml").unlink(missing_ok=True)  # a fresh logger every run
        code = run_ledl("calibrate", str(flights[0]), "--sheet", str(sheet), "--quiet",
                        "--out", str(target / "calibration.toml"))
    if code != 0:
        print(f"ledl calibrate failed (exit code {code})", file=sys.stderr)
    return code


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m ledlsim.demo", description=__doc__.split("\n")[0])
    p.add_argument("--out", default="demo-out", help="output directory (default demo-out)")
    p.add_argument("--flight", type=float, default=None,
                   help="flight length, s (default: the scenario's own, 310 s for day)")
    p.add_argument("--scenario", default="day",
                   help="flight-model scenario the logger records (default day)")
    p.add_argument("--baud", type=int, default=9600)
    p.add_argument("--speed", type=float, default=1.0,
                   help="simulated time speed-up (default 1: a true 9600-baud download)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-calibration", action="store_true",
                   help="skip the ground calibration: channels stay in ADC counts")
    args = p.parse_args(argv)
    if args.flight is None:
        from ledlmodel.scenarios import plan

        args.flight = plan(args.scenario).seconds
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    memory = out / "logger-memory.bin"
    if memory.exists():
        memory.unlink()  # a fresh logger every run
    if not args.no_calibration:
        code = calibrate(out, args.seed, time.time() - args.flight - 3600)
        if code != 0:
            return code
    print(f"simulated logger: recording a {args.flight:g} s flight ...", flush=True)
    with SimLogger(baud=args.baud, speed=args.speed, flights=[args.flight], memory=memory,
                   seed=args.seed, start_time=time.time() - args.flight - 60,
                   scenario=args.scenario) as sim:
        # the logger's clock has the flight ending a minute ago, as if it just landed
        print(f"logger on {sim.port} at {args.baud} baud; downloading ...", flush=True)
        t0 = time.monotonic()
        code = run_ledl("download", "--port", sim.port, "--baud", str(args.baud),
                        "--out", str(out), "--force", "--no-report")  # reported after the estimate
        real_s = time.monotonic() - t0
        stats = sim.line.stats()
    if code != 0:
        print(f"ledl download failed (exit code {code})", file=sys.stderr)
        return code
    print(f"\nline: {stats['bytes_to_host']} B to the host, {stats['bytes_to_logger']} B to "
          f"the logger in {real_s:.1f} s real ({real_s * args.speed:.1f} s simulated)")
    files = sorted(out.rglob("*.h5"))
    print(f"outputs in {out}/:")
    for path in sorted(p for p in out.rglob("*") if p.is_file()):
        print(f"  {path}  ({path.stat().st_size} B)")
    for path in files:
        summarise(path)
    if not files:
        return 1
    return debrief(sorted({f.parent for f in files}))


def debrief(logger_dirs):
    """Preliminary stability derivatives of every flight's usable rudder doublets
    (`ledl estimate --compare`: rigid and lag models, Table 6), then the debrief pack of
    each logger folder (`ledl report`, which shows them); prints where to open it."""
    for folder in logger_dirs:
        for flight in sorted(folder.glob("flight-*.h5")):
            print(f"\nstability derivatives of {flight.name} (ledl estimate --compare):",
                  flush=True)
            if run_ledl("estimate", str(flight), "--compare") != 0:
                print("  (no estimate: see the message above)", flush=True)
        index = folder / "report" / "index.html"
        code = run_ledl("report", str(folder), "--out", str(folder / "report"))
        if code != 0:
            print(f"ledl report failed (exit code {code})", file=sys.stderr)
            return code
        print(f"\ndebrief pack: open {index.resolve().as_uri()} in a browser")
    return 0


if __name__ == "__main__":
    sys.exit(main())
