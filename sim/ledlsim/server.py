"""`ledl sim`: the simulated logger on a pseudo-terminal.

    firmware (MicroPython unix port)  <-pty->  Line (paced, faults)  <-pty->  ledl / you
         ^ ADC FIFO <- signal source

`SimLogger` puts the pieces together for tests and the demo; `main(argv)` is the
command line (`ledl sim` calls it; so does `python -m ledlsim.server`). The first line
on stdout is the host's pty path; everything else goes to stderr.
"""

import argparse
import os
import signal
import sys
import tempfile
import threading
from pathlib import Path

from ledlsim import faults as fault_mod
from ledlsim import line as line_mod
from ledlsim.faults import from_args as faults_from_args  # noqa: F401  (its old home)
from ledlsim import ground, signals
from ledlsim.logger_proc import FIRMWARE_MAIN, LoggerDied, LoggerProcess
from ledlsim.signals import DEFAULT_LOGGER_ID  # noqa: F401 (its old home; still named here)


class SimLogger:
    """A running simulated logger: firmware, ADC feed and paced line.

    Use as a context manager. `port` is the pty path to open as the logger's serial
    port; `line` the `Line` (`line.stats()`: bytes each way, simulated elapsed);
    `memory_path` the FRAM image; `logger` the `LoggerProcess`.
    """

    def __init__(self, baud=9600, speed=1.0, flights=(), memory=None, scenario="synthetic",
                 seed=0, start_time=None, logger_id=None, link=None, truth=None,
                 faults_to_host=(), faults_to_logger=(), source=None,
                 firmware=FIRMWARE_MAIN, extra_args=(), micropython_args=(),
                 ready_timeout=None, encoding=None, sheet=None, rig_faults=(), params=None,
                 axes=None, buffer=0):
        self.baud, self.speed, self.flights = baud, speed, list(flights)
        self.buffer = buffer  # bytes a serial server / radio holds ahead of the line
        self._tmp = tempfile.TemporaryDirectory(prefix="ledlsim-")
        self.memory_path = Path(memory) if memory else Path(self._tmp.name) / "memory.bin"
        if source is None:  # a flight-model scenario is planned for the first flight's length
            source = signals.source_for(
                scenario, seed, seconds=self.flights[0] if self.flights else None,
                logger_id=logger_id, params=params, axes=axes, start_time=start_time,
                rig_faults=rig_faults)
        self.source = source
        # a recording that is not a flight (the calibration run) records itself
        if not self.flights and getattr(source, "own_flight_seconds", None):
            self.flights = [source.own_flight_seconds]
            flights = self.flights
        if sheet is not None:  # the ground crew's calibration sheet
            if not callable(getattr(source, "write_sheet", None)):
                raise ValueError(f"scenario {scenario!r} has no calibration sheet")
            try:
                source.write_sheet(sheet)
            except OSError as e:
                raise ValueError(f"--sheet {sheet}: {e.strerror or e}") from None
        if encoding is not None:  # the logger's data-page encoding (FORMAT.md)
            extra_args = (*extra_args, "--encoding", encoding)
        # the mount the source flies, into the configuration (and so each flight's header)
        for channel, axis in sorted((signals.source_axes(source) or {}).items()):
            extra_args = (*extra_args, "--axis", f"{channel}={axis}")
        # the pilot's event mark at each manoeuvre start (the flight model's `day`)
        for tick in getattr(source, "event_marks", ()):
            extra_args = (*extra_args, "--mark-tick", str(int(tick)))
        self.truth = Path(truth) if truth else None
        if self.truth and not signals.supports_truth(self.source):
            raise ValueError(f"scenario {scenario!r} cannot write a truth file")
        self.link = Path(link) if link else None
        # behind a buffer the logger's UART sends as fast as the buffer takes (line.py)
        self._logger_kw = dict(baud=0 if buffer else baud, speed=speed, flights=flights,
                               start_time=start_time, logger_id=logger_id,
                               extra_args=extra_args, firmware=firmware,
                               micropython_args=micropython_args,
                               workdir=self._tmp.name, ready_timeout=ready_timeout)
        self._faults = (faults_to_logger, faults_to_host)
        self.logger = self.line = self.port = None
        self._host_fds = ()
        self.returncode = None
        self.disconnected = False
        self.unplugged = False

    def start(self):
        try:
            self._start()
        except BaseException:
            try:
                self.stop()
            except LoggerDied:
                pass  # already being reported by the exception that stopped the start
            raise
        return self

    def _start(self):
        master, slave, self.port = line_mod.open_pty()
        line_mod.set_speed(slave, self.baud)  # where a host's port starts
        self._host_fds = (master, slave)  # the slave stays open: the host may come and go
        self.logger = LoggerProcess(self.memory_path, self.source, **self._logger_kw)
        self.logger.start()
        self.line = line_mod.Line(master, self.logger.uart_fd, self.baud, self.speed,
                                  *self._faults, host_tty=slave,
                                  logger_tty=self.logger.uart_tty,
                                  host_buffer=self.buffer).start()
        self._make_link()

    def _make_link(self):
        if self.link:
            if self.link.is_symlink():
                self.link.unlink()
            self.link.symlink_to(self.port)

    def check(self):
        """Raise if the firmware or the line has failed."""
        if self.logger is not None:
            self.logger.check()
        if self.line is not None and self.line.error is not None:
            raise RuntimeError(f"line failed: {self.line.error!r}")

    def power_cycle(self, off_s=0.0):
        """Power the logger off and on: the firmware is killed (bytes sent to it while
        it is off are lost) and boots again on the same memory."""
        self.line.to_logger.enabled = False
        try:
            self.logger.power_cycle(off_s)
        finally:
            self.line.to_logger.enabled = True

    def disconnect(self):
        """Pull the cable: nothing passes either way until `reconnect()`."""
        self.line.silence()
        self.disconnected = True

    def reconnect(self):
        self.line.reconnect()
        self.disconnected = False

    def unplug(self):
        """Pull the USB-serial adapter out: the host's pty disappears (its path and the
        `link` symlink with it); a host holding it open gets EOF/EIO on its next read,
        which pyserial reports as a SerialException, as for a real unplugged adapter.
        Bytes the logger sends meanwhile are lost."""
        self.line.unplug_host()
        for fd in self._host_fds:
            os.close(fd)
        self._host_fds = ()
        if self.link and self.link.is_symlink():
            self.link.unlink()
        self.unplugged = True

    def replug(self):
        """Plug it back in: a new pty (`port` changes, as /dev/ttyUSB0 may become
        /dev/ttyUSB1), and the `link` symlink, the stable name, points to it again."""
        master, slave, self.port = line_mod.open_pty()
        line_mod.set_speed(slave, self.baud)
        self._host_fds = (master, slave)
        self.line.replug_host(master, slave)
        self._make_link()
        self.unplugged = False

    def stop(self):
        """Stop the line and the firmware (SIGTERM); returns the firmware's exit code.
        Raises LoggerDied if the firmware had died on its own. Idempotent."""
        if self._tmp is None:
            return self.returncode
        try:
            if self.line is not None:
                self.line.stop()
            if self.logger is not None:
                self.returncode = self.logger.stop()
        finally:
            if self.truth and self.logger is not None:
                self.source.write_truth(self.truth)  # every tick the feeder handed out
            for fd in self._host_fds:
                os.close(fd)
            self._host_fds = ()
            if self.link and self.link.is_symlink():
                self.link.unlink()
            self._tmp.cleanup()
            self._tmp = None
        return self.returncode

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


# --- the command line -------------------------------------------------------------------


def _param(text):
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError("NAME=VALUE, e.g. lateral.Cnbeta=0.0007")
    return name.strip(), value.strip()


def build_parser():
    p = argparse.ArgumentParser(
        prog="ledl sim", description="Run the simulated logger on a pty. Prints the pty "
        "path as the first line on stdout, then serves until SIGINT or SIGTERM.")
    p.add_argument("--baud", type=int, default=9600, help="line and UART baud rate, 8N1; "
                   "0: unpaced (default 9600)")
    p.add_argument("--speed", type=float, default=1.0,
                   help="simulated time runs this many times faster than real time")
    p.add_argument("--flight", type=float, action="append", default=[], metavar="SECONDS",
                   help="record a flight of this length before serving (repeatable)")
    p.add_argument("--memory", metavar="FILE",
                   help="the 512 KiB FRAM image (default: a temporary file, deleted at exit)")
    p.add_argument("--scenario", default="synthetic",
                   help="signal source; 'list' prints the names and exits")
    p.add_argument("--seed", type=int, default=0, help="seed of the signal source")
    p.add_argument("--start-time", type=float, metavar="UNIX",
                   help="set the logger's clock to this Unix time at boot")
    p.add_argument("--encoding", choices=("arice", "rice", "plain"),
                   help="set the logger's data-page encoding (default: as configured; a new "
                        "logger compresses)")
    p.add_argument("--logger-id", type=int, metavar="N",
                   help="logger id, if the memory has no configuration yet")
    p.add_argument("--link", metavar="PATH", help="also make a symlink PATH to the pty")
    p.add_argument("--truth", metavar="FILE",
                   help="have the flight-model scenario write its true states here")
    p.add_argument("--sheet", metavar="FILE",
                   help="--scenario calibration: write the ground crew's calibration sheet "
                        "(the known value held after each mark) here, for ledl calibrate")
    p.add_argument("--rig-fault", action="append", default=[],
                   metavar="slip:CH:POINT:DELTA|reversed:CH",
                   help="--scenario calibration: a bad run. slip: channel CH slips by DELTA "
                        "(its units) during the hold of its POINT-th point (from 1); "
                        "reversed: CH is wired the wrong way round (repeatable)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="override a flight-model parameter, named as in the truth file's "
                        "parameters (e.g. lateral.Cnbeta=0.0007, control_through_boom=false); "
                        "repeatable")
    p.add_argument("--axes", choices=("lateral", "longitudinal"), help="the gyro and "
                   "accelerometer mount, flown and written into the channel table (SIM.md)")
    p.add_argument("--buffer", type=int, default=0, metavar="BYTES",
                   help="a serial server or radio link holding up to BYTES between the "
                        "logger and the paced line: the logger sends as fast as it takes "
                        "them, the line drains it at --baud (default 0: none)")
    ground.add_arguments(p)  # --ground-crew, --sensor-fault, --battery-mv
    faults = fault_mod.add_arguments(p)  # --ber, --drop, ..., --silence, --fault-seed
    faults.add_argument("--unplug", type=fault_mod.window, action="append", default=[],
                        metavar="AT:MS", help="the USB-serial adapter is pulled out at AT "
                        "simulated seconds and plugged back in MS ms later: the pty "
                        "vanishes and a new one appears (use --link for a stable name)")
    faults.add_argument("--power-cycle", type=float, action="append", default=[],
                        metavar="AT", help="power-cycle the logger at AT simulated seconds")
    faults.add_argument("--usr2", choices=("cable", "usb"), default="cable",
                        help="what SIGUSR2 toggles: the RS-232 cable (silence, default) or "
                        "the USB adapter (the port vanishes)")
    p.add_argument("--firmware", default=str(FIRMWARE_MAIN), help=argparse.SUPPRESS)
    p.add_argument("--ready-timeout", type=float, help=argparse.SUPPRESS)
    p.add_argument("--firmware-arg", action="append", default=[], help=argparse.SUPPRESS)
    return p


def _say(text):
    print(f"ledl sim: {text}", file=sys.stderr, flush=True)


def _handle_request(sim, signum, usr2="cable"):
    """SIGUSR1: power-cycle the logger. SIGUSR2: pull the cable / plug it back in (or
    the USB adapter, with --usr2 usb)."""
    if signum == signal.SIGUSR1:
        _say("power cycle")
        sim.power_cycle()
    elif usr2 == "usb":
        _say("USB adapter plugged back in" if sim.unplugged else "USB adapter pulled out")
        sim.replug() if sim.unplugged else sim.unplug()
        if not sim.unplugged:
            _say(f"port {sim.port}")
    elif sim.disconnected:
        print("ledl sim: line reconnected", file=sys.stderr, flush=True)
        sim.reconnect()
    else:
        print("ledl sim: line disconnected", file=sys.stderr, flush=True)
        sim.disconnect()


def _schedule(args):
    """[(simulated time, action)] of the --unplug and --power-cycle events, in order."""
    events = [(at, "power_cycle") for at in args.power_cycle]
    for at, duration in args.unplug:
        events += [(at, "unplug"), (at + duration, "replug")]
    return sorted(events)


def _until_next(sim, schedule):
    """Real seconds to sleep: until the next event, at most 0.2."""
    if not schedule:
        return 0.2
    return min(0.2, max(0.0, (schedule[0][0] - sim.line.sim_elapsed()) / sim.speed))


def _run_due(sim, schedule):
    while schedule and schedule[0][0] <= sim.line.sim_elapsed():
        _at, action = schedule.pop(0)
        _say({"power_cycle": "power cycle", "unplug": "USB adapter pulled out",
              "replug": "USB adapter plugged back in"}[action])
        getattr(sim, action)()
        if action == "replug":
            _say(f"port {sim.port}")


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.scenario == "list":
        print("\n".join(signals.scenario_names()))
        return 0
    stop, wake = threading.Event(), threading.Event()
    requests = []  # signals asking for a power cycle or a (dis)connect, in order

    def on_request(signum, _frame):
        requests.append(signum)
        wake.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: (stop.set(), wake.set()))
    for sig in (signal.SIGUSR1, signal.SIGUSR2):
        signal.signal(sig, on_request)
    try:
        source = ground.source_from_args(args)  # None: the scenario's source
        sim = SimLogger(
            baud=args.baud, speed=args.speed, flights=args.flight, memory=args.memory,
            scenario=args.scenario, seed=args.seed, start_time=args.start_time,
            logger_id=args.logger_id, link=args.link, truth=args.truth, encoding=args.encoding,
            sheet=args.sheet, rig_faults=args.rig_fault,
            faults_to_host=fault_mod.from_args(args, "to_host"),
            faults_to_logger=fault_mod.from_args(args, "to_logger"),
            firmware=args.firmware, extra_args=ground.firmware_args(args),
            ready_timeout=args.ready_timeout, params=args.param, axes=args.axes,
            source=source, buffer=args.buffer)
        with sim:
            print(sim.port, flush=True)
            print(f"ledl sim: serving on {sim.port} at {args.baud} baud, speed {args.speed}, "
                  f"memory {sim.memory_path}", file=sys.stderr, flush=True)
            schedule = _schedule(args)
            while not stop.is_set():
                wake.wait(_until_next(sim, schedule))
                wake.clear()
                while requests and not stop.is_set():
                    _handle_request(sim, requests.pop(0), args.usr2)
                _run_due(sim, schedule)
                sim.check()
    except (KeyError, ValueError, FileNotFoundError, LoggerDied, RuntimeError) as e:
        print(f"ledl sim: {e.args[0] if isinstance(e, KeyError) else e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
