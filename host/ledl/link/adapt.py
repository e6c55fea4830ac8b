"""The data packet size, adapted to the error rate the line shows (docs/HOST.md).

A data packet of `chunk` bytes is `chunk + 16` bytes on the wire. With independent bit
errors at rate b a packet of n bytes carries k flipped bits with Poisson probability
(lambda = 8 n b); the receiver repairs one (link.py), so a packet is usable with
probability e^-lambda (1 + lambda), and the payload per wire byte is

    efficiency(chunk) = chunk / (chunk + 16) * e^-lambda (1 + lambda)

`ChunkPolicy` estimates b from the packets it sees (clean, repaired, lost), with an
exponential memory of about `MEMORY` packets, and picks the size in SIZES that maximises
that figure, moving only when the gain is worth it (hysteresis), up and down.
"""
import math

SIZES = (2048, 1024, 512, 256, 128, 64, 32)
OVERHEAD = 16  # framing (10) + seq and offset (6)
MEMORY = 24.0  # packets: the estimate's exponential memory
MIN_EVIDENCE = 4.0  # packets seen before the size may move
GAIN = 1.03  # a new size must promise 3 % more payload per wire byte


def efficiency(chunk, ber):
    lam = 8 * (chunk + OVERHEAD) * ber
    return chunk / (chunk + OVERHEAD) * math.exp(-lam) * (1 + lam)


class ChunkPolicy:
    """`chunk` is the size to ask for; `observe(...)` feeds it what the line did."""

    def __init__(self, fixed=0, start=SIZES[0]):
        self.fixed = fixed  # a size the user asked for: never moves
        self.chunk = fixed or start
        self.packets = 0.0  # decayed counts
        self.clean = 0.0
        self.bits = 0.0
        self.since_change = 0.0
        self.changes = []  # (from, to), for the report and the tests

    def observe(self, nbytes, outcome):
        """One data packet of `nbytes` on the wire: outcome 'clean', 'repaired' or 'lost'."""
        keep = 1 - 1 / MEMORY
        self.packets = self.packets * keep + 1
        self.clean = self.clean * keep + (outcome == "clean")
        self.bits = self.bits * keep + 8 * nbytes
        self.since_change += 1
        self._decide()

    def ber(self):
        """Estimated bit error rate (0 until an error has been seen)."""
        if self.packets <= 0 or self.clean >= self.packets:
            return 0.0
        clean = max(self.clean, 0.5)  # every packet lost: a floor, not infinity
        return -math.log(clean / self.packets) / (self.bits / self.packets)

    def best(self):
        ber = self.ber()
        return max(SIZES, key=lambda c: efficiency(c, ber))

    def _decide(self):
        if self.fixed or self.since_change < MIN_EVIDENCE:
            return
        ber, best = self.ber(), self.best()
        quiet = self.packets - self.clean < 0.1  # no error left in the memory
        if best != self.chunk and (quiet or
                                   efficiency(best, ber) > GAIN * efficiency(self.chunk, ber)):
            self.changes.append((self.chunk, best))
            self.chunk = best
            self.since_change = 0.0
