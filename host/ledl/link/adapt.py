"""The data packet size, adapted to the error rate the line shows (docs/HOST.md).

A data packet of `chunk` bytes is `chunk + 16` bytes on the wire. With independent bit
errors at rate b a packet of n bytes carries k flipped bits with Poisson probability
(lambda = 8 n b); the receiver repairs one (link.py), so a packet is usable with
probability e^-lambda (1 + lambda), and the payload per wire byte is

    efficiency(chunk) = chunk / (chunk + 16) * e^-lambda (1 + lambda)

`ChunkPolicy` estimates b from the packets it sees (clean, repaired, lost), with an
exponential memory of about `MEMORY` packets, and picks the size in SIZES that maximises
that figure, moving only when the gain is worth it (hysteresis), up and down.

A download starts at START bytes a packet: on a line at 1e-4 a 2 KiB packet survives
half the time, so the first few packets at full size would cost more than the whole
measurement (512: 0.90 at 1e-4, 256 would give 0.92 but 3 % more framing while a clean
line climbs). While few errors have been seen the estimate carries half an error of
prior (the rate the evidence cannot yet exclude), so a clean line climbs to whole pages
within a few kilobytes and a noisy one settles at once; on a quiet line the size only
moves up.
"""
import math

SIZES = (2048, 1024, 512, 256, 128, 64, 32)
FRAMING = 10  # sync, header and CRC of every packet (PROTOCOL.md Packets)
OVERHEAD = FRAMING + 6  # + seq and offset in front of the data
MEMORY = 24.0  # packets: the estimate's exponential memory, at least ...
MEMORY_BITS = 8 * 12288.0  # ... and at least 12 KiB of line: small packets see few errors
MIN_EVIDENCE = 4.0  # packets seen before the size may move
GAIN = 1.03  # a new size must promise 3 % more payload per wire byte (1 % wavered more
# on the simulated line at 1e-5: each move that proves wrong costs a lost packet)
START = 512  # the first packets: 0.90 at BER 1e-4 (256: 0.92), ~1.5 % on a clean line
PRIOR = 0.5  # errors assumed before any is seen
PRIME_MIN = 256  # wire bytes a packet needs to say something about the line (a short
# reply at 1e-4 is clean 97 % of the time: a few of them would only feed the prior)


def efficiency(chunk, ber):
    lam = 8 * (chunk + OVERHEAD) * ber
    return chunk / (chunk + OVERHEAD) * math.exp(-lam) * (1 + lam)


class ChunkPolicy:
    """`chunk` is the size to ask for; `observe(...)` feeds it what the line did."""

    def __init__(self, fixed=0, start=START):
        self.fixed = fixed  # a size the user asked for: never moves
        self.chunk = fixed or start
        self.packets = 0.0  # decayed counts
        self.clean = 0.0
        self.bits = 0.0
        self.since_change = 0.0
        self.since_error = 0  # packets in a row without a bit error
        self.changes = []  # (from, to), for the report and the tests

    def observe(self, nbytes, outcome):
        """One data packet of `nbytes` on the wire: outcome 'clean', 'repaired' or 'lost'."""
        keep = max(1 - 1 / MEMORY, math.exp(-8 * nbytes / MEMORY_BITS))
        self.packets = self.packets * keep + 1
        self.clean = self.clean * keep + (outcome == "clean")
        self.bits = self.bits * keep + 8 * nbytes
        self.since_change += 1
        self.since_error = self.since_error + 1 if outcome == "clean" else 0
        self._decide()

    def prime(self, packets):
        """Start from what the line has already shown: stream packets received before
        the first request (a dead host's stream, kept by the session). Packets that
        arrived are the survivors, so this leans optimistic; the losses show soon."""
        for packet in packets:
            wire = len(packet.payload) + FRAMING
            if wire >= PRIME_MIN:
                self.observe(wire, "clean")

    def ber(self):
        """Estimated bit error rate, with PRIOR errors' worth of doubt (0 before any
        packet)."""
        if self.packets <= 0:
            return 0.0
        clean = max(self.clean, 0.5)  # every packet lost: a floor, not infinity
        survive = (clean + PRIOR) / (self.packets + 2 * PRIOR) if self._few_errors() \
            else clean / self.packets
        return -math.log(min(survive, 1.0)) / (self.bits / self.packets)

    def _few_errors(self):
        return self.packets - self.clean < PRIOR  # less than half an error remembered

    def best(self):
        ber = self.ber()
        return max(SIZES, key=lambda c: efficiency(c, ber))

    def _decide(self):
        if self.fixed or self.since_change < MIN_EVIDENCE:
            return
        ber, best = self.ber(), self.best()
        quiet = self._few_errors() and self.since_error >= 2 * MIN_EVIDENCE
        if best != self.chunk and ((quiet and best > self.chunk) or
                                   efficiency(best, ber) > GAIN * efficiency(self.chunk, ber)):
            self.changes.append((self.chunk, best))
            self.chunk = best
            self.since_change = 0.0
