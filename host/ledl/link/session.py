"""A connection to one logger that survives the real world (docs/HOST.md "Sessions").

`Session` wraps a Client and keeps it talking: it finds the logger at 9600 baud (or at
the faster speed an interrupted session left it at), negotiates a faster speed when
both ends allow it (PROTOCOL.md SET_BAUD), falls back to 9600 when the faster link
misbehaves, and after a request brought nothing it tells silence (cable out, logger
rebooting) from a port that vanished (USB adapter unplugged: reopened by name).
"""
import time

from .. import formats as f
from ..errors import DeviceError, LedlError, LinkError
from .port import SETTLE_S, PortGone


class NoLogger(LinkError):
    """Nothing like a logger answers on the port: fail now, not patiently."""


# The PING that proves a new speed: 64 bytes of the patterns a marginal link garbles
# first (all-zero and all-one bytes, alternating bits, the sync word, CR LF, XON/XOFF)
PROBE = bytes([0x00, 0xFF, 0x55, 0xAA, 0xEB, 0x90, 0x0D, 0x0A, 0x11, 0x13]) * 6 + b"ledl"
PROBATION_SLACK_S = 1.0  # beyond the logger's f.PROBATION_S: its clock and the line's
STALE_NOTE_S = 10.0  # while a stale stream drains, say so this often


class Session:
    """`connect()` once, then `recover(deadline)` whenever a request brought nothing."""

    def __init__(self, client, baud_max=f.DEFAULT_BAUD, log=None):
        self.client = client
        self.link = client.link
        self.baud_max = baud_max
        self.log = log or (lambda message: None)
        self.logger_id = None
        self.bad_bauds = set()  # speeds that misbehaved in this session
        self.bauds_used = [self.link.baud]
        self.fallbacks = 0
        self.stale = []  # packets of a stream a dead host left running (verified data)
        self._told = 0.0  # when the log last said so

    # --- connecting ----------------------------------------------------------------------
    def connect(self):
        """End any stream a dead host left running (its packets kept in `stale`),
        IDENTIFY (at the port's baud, else at baud_max, else, when bytes came at the
        wrong speed, at the other speeds: an interrupted session may have left the
        logger there), then speed up if allowed.

        NoLogger (fail at once, naming the port) when no ledl packet came back at all."""
        start, t0 = self.link.baud, time.monotonic()
        ident = self._hello()
        others = [self.baud_max] if self.baud_max > start else []
        for baud in others + sorted(b for b in f.BAUDS if b not in (start, self.baud_max)):
            echoes = self.link.packets_in and self.link.echoes_in == self.link.packets_in
            if ident is not None or echoes:
                break
            if baud != self.baud_max and not self.link.bytes_in:
                break  # silence: no logger is streaming at another speed either
            self._switch_host(baud)
            ident = self._hello(thorough=baud == self.baud_max)
        if ident is None:
            self._switch_host(start)
            heard = self.link.heard()
            cls = LinkError if self.link.packets_in > self.link.echoes_in else NoLogger
            raise cls(f"no logger answers on {self.link.url or 'the port'} at "
                      f"{start}{'+' if others else ''} baud after "
                      f"{time.monotonic() - t0:.1f} s ({heard}): wrong port, logger off "
                      f"or not connected?")
        self.logger_id = ident.logger_id
        if self.link.baud > max(self.baud_max, start):
            self.fall_back()  # found above what this session may use: back to 9600
        self.speed_up()
        return ident

    def _hello(self, thorough=True):
        """IDENTIFY after ending a stale stream; not thorough: only if ABORT was answered
        (a quick look at a speed the logger might have been left at)."""
        try:
            if not self.client.end_stream(keep=self._keep) and not thorough:
                return None
            return self.client.identify()
        except PortGone:
            raise
        except LinkError:
            return None

    def _keep(self, packet):
        """A packet of a stale stream: kept, and said now and then during a long wait."""
        self.stale.append(packet)
        now = time.monotonic()
        if now - self._told >= STALE_NOTE_S:
            if self._told:
                kib = sum(len(p.payload) for p in self.stale) / 1024
                self.log(f"a stream a dead host left running is still arriving ({kib:.0f} "
                         f"KiB so far, kept); waiting for the logger's answer behind it")
            self._told = now

    def speed_up(self):
        """Negotiate the fastest speed both ends allow; True if the link got faster."""
        for baud in sorted(f.BAUDS, reverse=True):
            if self.link.baud < baud <= self.baud_max and baud not in self.bad_bauds:
                if self._try_baud(baud):
                    return True
        return False

    def _try_baud(self, baud):
        old = self.link.baud
        try:
            self.client.set_baud(baud)
        except DeviceError:
            self.bad_bauds.add(baud)  # the logger does not offer it
            return False
        except LinkError:
            return False  # no answer: still at the old speed (or reverting to 9600)
        self._switch_host(baud)
        if self._probe():
            self.log(f"link at {baud} baud")
            return True
        self.bad_bauds.add(baud)
        self.log(f"{baud} baud failed its check; back to {old}")
        self._switch_host(f.DEFAULT_BAUD)
        self._await_probation()
        return False

    def _switch_host(self, baud):
        self.link.set_baud(baud)
        if self.bauds_used[-1] != baud:
            self.bauds_used.append(baud)
        time.sleep(SETTLE_S)  # PROTOCOL.md: nothing at the new speed before this

    def _probe(self, retries=1):
        try:
            self.client.ping(PROBE, retries=retries)
            return True
        except PortGone:
            raise
        except LinkError:
            return False

    def _await_probation(self):
        """After a failed switch the logger reverts to 9600 within f.PROBATION_S."""
        deadline = time.monotonic() + f.PROBATION_S + PROBATION_SLACK_S
        while time.monotonic() < deadline:
            if self._probe(retries=0):
                return True
        return False

    # --- falling back and recovering -------------------------------------------------
    def fall_back(self):
        """Back to 9600 (the faster link misbehaves). True when 9600 answers."""
        if self.link.baud == f.DEFAULT_BAUD:
            return self._probe()
        self.bad_bauds.add(self.link.baud)
        self.fallbacks += 1
        self.log(f"{self.link.baud} baud misbehaves; falling back to {f.DEFAULT_BAUD}")
        try:  # blind: its OK may never arrive, and the logger switches anyway
            self.client.set_baud(f.DEFAULT_BAUD)
        except LedlError:
            pass
        self._switch_host(f.DEFAULT_BAUD)
        return self._probe() or self._await_probation()

    def recover(self, deadline):
        """A request brought nothing: make the link answer again before `deadline`.

        True when the logger answers (at any speed). A port that vanished is reopened
        by name; a logger that rebooted (power cycle) is found at 9600 again."""
        try:
            if self._probe():
                return True
            if self.link.baud != f.DEFAULT_BAUD and self.fall_back():
                return True
            return False
        except PortGone as exc:
            self.log(f"port lost ({exc}); waiting for it to come back")
            if not self.link.reopen(deadline):
                return False
            self.log("port back")
            return self._check_same_logger()

    def _check_same_logger(self):
        try:
            ident = self.client.identify()
        except PortGone:
            return False
        except LinkError:
            return self.link.baud != f.DEFAULT_BAUD and self.fall_back()
        if ident.logger_id != self.logger_id:
            raise LinkError(f"the port now leads to logger {ident.logger_id}, "
                            f"not {self.logger_id}")
        return True

    def close(self):
        """Leave the logger at 9600 for whoever talks to it next (best effort)."""
        if self.link.baud != f.DEFAULT_BAUD:
            try:
                self.client.set_baud(f.DEFAULT_BAUD)
            except LedlError:
                pass
            self._switch_host(f.DEFAULT_BAUD)
