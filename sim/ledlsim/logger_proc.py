"""Run the real firmware under the MicroPython unix port.

`LoggerProcess` gives the firmware (`firmware/main_unix.py`, command line in
docs/ARCHITECTURE.md, "The unix board") what a board would have:

- a UART: the slave of a raw pty; the simulator keeps the master (`uart_fd`) for the
  line, and keeps a slave fd open too, so that the pty survives the firmware's restarts;
- an ADC: a FIFO fed by a writer thread from a signal source, one tick of `n_channels`
  little-endian int16 counts per 200 Hz oversample. The writer blocks while the FIFO is
  full, so the firmware's reads pace the source (the FIFO is shrunk to one page, so that
  what the firmware reads is at most ~0.6 s old);
- a memory file, which outlives the process (power cycles keep it).

The firmware prints `ready` on stdout once it serves the UART (after any `--flight`
fast-forward recordings); `start()` waits for that line.
"""

import errno
import fcntl
import os
import select
import signal
import subprocess
import sys
import tempfile
import termios
import threading
import time
from collections import deque
from pathlib import Path

from ledlsim.line import open_pty, set_speed

REPO = Path(__file__).resolve().parents[2]
FIRMWARE_MAIN = REPO / "firmware" / "main_unix.py"
MICROPYTHON = Path(sys.executable).parent / "micropython"
READY = "ready"
FIFO_PIPE_SIZE = 4096
_TICKS_PER_WRITE = 20  # 0.1 s of signal per write


class LoggerDied(RuntimeError):
    """The firmware exited when it should not have; carries its exit code and stderr."""

    def __init__(self, message, returncode=None, stderr=""):
        tail = stderr.strip()[-4000:]
        super().__init__(f"{message} (exit code {returncode})" + (f":\n{tail}" if tail else ""))
        self.returncode, self.stderr = returncode, stderr


class AdcFeeder:
    """Writes a signal source into a FIFO, reopening it whenever the reader comes back."""

    def __init__(self, path, source):
        self.path, self.source = path, source
        self.ticks_written = 0
        self._stop = threading.Event()
        self._pending = b""
        self._thread = threading.Thread(target=self._run, name="ledlsim-adc", daemon=True)
        self.error = None

    def start(self):
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=5)

    def _run(self):
        try:
            while not self._stop.is_set():
                fd = self._open()
                if fd is not None:
                    self._feed(fd)
                    os.close(fd)
        except Exception as e:  # reported by the owner
            self.error = e

    def _open(self):
        """Open the FIFO for writing once a reader has it open (polls every 10 ms)."""
        while not self._stop.is_set():
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_NONBLOCK)
            except OSError as e:
                if e.errno != errno.ENXIO:  # ENXIO: no reader yet
                    raise
                self._stop.wait(0.01)
                continue
            try:
                fcntl.fcntl(fd, fcntl.F_SETPIPE_SZ, FIFO_PIPE_SIZE)
            except OSError:
                pass
            return fd
        return None

    def _feed(self, fd):
        poller = select.poll()
        poller.register(fd, select.POLLOUT)
        while not self._stop.is_set():
            if not self._pending:
                ticks = self.source.next_ticks(_TICKS_PER_WRITE)
                if len(ticks) == 0:
                    return self._stop.wait()  # the source has ended: no more samples
                self._pending = ticks.astype("<i2", copy=False).tobytes()
            if not poller.poll(100):
                continue
            try:
                n = os.write(fd, self._pending)
            except BlockingIOError:
                continue
            except BrokenPipeError:  # the firmware closed the ADC (exit or restart)
                return
            self._pending = self._pending[n:]
            self.ticks_written += n // (2 * self.source.n_channels)


class LoggerProcess:
    """The firmware as a process: start, wait until ready, stop, power-cycle.

    `uart_fd` is the master of the UART pty (for the line); `uart_path` its slave.
    """

    def __init__(self, memory, source, baud=9600, speed=1.0, flights=(), start_time=None,
                 logger_id=None, extra_args=(), firmware=FIRMWARE_MAIN,
                 micropython=MICROPYTHON, micropython_args=(), workdir=None,
                 ready_timeout=None):
        self.memory, self.source = Path(memory), source
        self.baud, self.speed = baud, speed
        self.flights, self.start_time, self.logger_id = list(flights), start_time, logger_id
        self.extra_args = list(extra_args)
        self.firmware, self.micropython = Path(firmware), Path(micropython)
        self.micropython_args = list(micropython_args)  # e.g. ("-X", "heapsize=200K")
        self.ready_timeout = ready_timeout
        self._tmp = None
        if workdir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="ledlsim-logger-")
            workdir = self._tmp.name
        self.workdir = Path(workdir)
        self.adc_path = self.workdir / "adc.fifo"
        os.mkfifo(self.adc_path)
        self.uart_fd, self._uart_slave, self.uart_path = open_pty()
        self.uart_tty = self._uart_slave  # the line reads the firmware's speed from it
        self.feeder = AdcFeeder(self.adc_path, source).start()
        self.proc = None
        self.stdout_lines = deque(maxlen=200)
        self.stderr_chunks = deque(maxlen=64)
        self._ready = threading.Event()
        self.boots = 0
        self._stopping = False
        self._readers = []

    # --- life cycle -----------------------------------------------------------------

    def command(self, first_boot=True):
        cmd = [str(self.micropython), *self.micropython_args, str(self.firmware),
               "--memory", str(self.memory),
               "--uart", self.uart_path, "--adc", str(self.adc_path),
               "--baud", str(self.baud), "--speed", repr(float(self.speed))]
        if first_boot:  # a power cycle neither re-records flights nor keeps the clock
            for seconds in self.flights:
                cmd += ["--flight", repr(float(seconds))]
            if self.start_time is not None:
                cmd += ["--start-time", repr(float(self.start_time))]
        if self.logger_id is not None:
            cmd += ["--logger-id", str(int(self.logger_id))]
        return cmd + self.extra_args

    def start(self):
        """Boot the firmware and wait until it serves (prints `ready`)."""
        if not self.firmware.exists():
            raise FileNotFoundError(f"no firmware entry {self.firmware}")
        termios.tcflush(self._uart_slave, termios.TCIOFLUSH)  # a fresh UART: no stale bytes
        self._reset_speed()  # and at its boot speed, whatever the last run had set
        self._ready.clear()
        self.stdout_lines.clear()
        self.stderr_chunks.clear()
        self.proc = subprocess.Popen(
            self.command(first_boot=self.boots == 0), stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
        self.boots += 1
        self._readers = [threading.Thread(target=target, args=(stream,), daemon=True)
                         for target, stream in ((self._read_stdout, self.proc.stdout),
                                                (self._read_stderr, self.proc.stderr))]
        for t in self._readers:
            t.start()
        self._wait_ready()
        return self

    def _reset_speed(self):
        set_speed(self._uart_slave, self.baud)

    def _wait_ready(self):
        timeout = self.ready_timeout
        if timeout is None:  # fast-forward runs as fast as MicroPython filters
            timeout = 60.0 + 2.0 * sum(self.flights) if self.boots == 1 else 60.0
        deadline = time.monotonic() + timeout
        while not self._ready.wait(0.05):
            if self.proc.poll() is not None:
                self._join_readers()  # its last lines may still be on their way
                if self._ready.is_set():
                    return  # it was ready, then died: check() reports that
                raise LoggerDied("firmware exited before it was ready",
                                 self.proc.returncode, self.stderr)
            if time.monotonic() > deadline:
                self._kill()
                raise LoggerDied(f"firmware not ready within {timeout:.0f} s",
                                 self.proc.returncode, self.stderr)

    def _join_readers(self):
        """After the process has exited: let the readers collect its last output."""
        for t in self._readers:
            t.join(timeout=2)

    def _read_stdout(self, stream):
        for raw in stream:
            line = raw.decode("utf-8", "replace").rstrip("\r\n")
            self.stdout_lines.append(line)
            if line.strip() == READY:
                self._ready.set()

    def _read_stderr(self, stream):
        for chunk in iter(lambda: stream.read1(4096), b""):
            self.stderr_chunks.append(chunk)

    @property
    def stderr(self):
        """What the firmware said on stderr and, after it, what else it printed on
        stdout (the unix port prints an uncaught exception's traceback on stdout)."""
        err = b"".join(self.stderr_chunks).decode("utf-8", "replace")
        out = [line for line in self.stdout_lines if line.strip() != READY]
        return err + "".join(line + "\n" for line in out[-40:])

    @property
    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def check(self):
        """Raise LoggerDied if the firmware has exited (or a helper thread failed)."""
        if self.proc is not None and not self._stopping and self.proc.poll() is not None:
            self._join_readers()
            raise LoggerDied("firmware exited", self.proc.returncode, self.stderr)
        if self.feeder.error is not None:
            raise RuntimeError(f"ADC feeder failed: {self.feeder.error!r}")

    def terminate(self, timeout=10.0):
        """SIGTERM the firmware and wait; returns its exit code (SIGKILL after timeout)."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self._kill()
        return self.proc.returncode

    def _kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()

    def power_cycle(self, off_s=0.0):
        """Cut the power (SIGKILL, mid-write if it happens to be writing), wait `off_s`
        real seconds, boot again with the same memory file (no flights, no clock)."""
        self._kill()
        if off_s:
            time.sleep(off_s)
        return self.start()

    def stop(self):
        """Stop the firmware (SIGTERM) and the feeder, release the pty and the FIFO.

        Raises LoggerDied if the firmware had already died on its own."""
        died = self.proc is not None and self.proc.poll() is not None
        self._stopping = True
        code = self.terminate()
        if self.proc is not None:
            self._join_readers()
        self.feeder.stop()
        for fd in (self.uart_fd, self._uart_slave):
            try:
                os.close(fd)
            except OSError:
                pass
        if self._tmp is not None:
            self._tmp.cleanup()
        if died and code not in (0, -signal.SIGTERM):
            raise LoggerDied("firmware had exited", code, self.stderr)
        return code

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
