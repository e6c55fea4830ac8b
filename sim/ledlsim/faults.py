"""Faults a serial line can have, applied to each chunk of bytes one direction delivers
(`Fault.apply(data, t_sim) -> bytes`): bit errors, error bursts, dropped and inserted
bytes, and silence (a dead or unplugged cable). Every random fault takes a seed, so a
faulty download can be repeated exactly. `ledlsim.line.Direction` holds a list of them;
`add_arguments` / `from_args` are their `ledl sim` options.
"""

import argparse

import numpy as np


class Fault:
    """Transforms the bytes of one direction as they are delivered.

    `apply(data, t_sim)` gets each delivered chunk and the simulated time (seconds since
    the line started) and returns what the receiver gets instead.
    """

    def apply(self, data, t_sim):
        return data


class BitErrors(Fault):
    """Flips each bit independently with probability `ber` (seeded)."""

    def __init__(self, ber, seed=0):
        self.ber = float(ber)
        self.rng = np.random.default_rng(seed)
        self.flipped = 0
        self._skip = self._next_skip()  # bits to pass before the next flip

    def _next_skip(self):
        return int(self.rng.geometric(self.ber)) - 1 if self.ber > 0 else None

    def apply(self, data, t_sim):
        if self._skip is None:
            return data
        nbits = 8 * len(data)
        if self._skip >= nbits:
            self._skip -= nbits
            return data
        out = bytearray(data)
        bit = self._skip
        while bit < nbits:
            out[bit >> 3] ^= 1 << (bit & 7)
            self.flipped += 1
            bit += 1 + self._next_skip()
        self._skip = bit - nbits
        return bytes(out)


class Bursts(Fault):
    """Error bursts: each byte starts a burst with probability `rate`; a burst replaces
    `length` bytes with random ones (seeded)."""

    def __init__(self, rate, length=8, seed=0):
        self.rate, self.length = float(rate), int(length)
        self.rng = np.random.default_rng(seed)
        self._left = 0
        self.bursts = 0

    def apply(self, data, t_sim):
        out = bytearray(data)
        starts = self.rng.random(len(out)) < self.rate
        for i in range(len(out)):
            if self._left == 0 and starts[i]:
                self._left = self.length
                self.bursts += 1
            if self._left:
                out[i] = int(self.rng.integers(256))
                self._left -= 1
        return bytes(out)


class DropBytes(Fault):
    """Drops each byte with probability `rate` (seeded): a byte lost to a framing error."""

    def __init__(self, rate, seed=0):
        self.rate = float(rate)
        self.rng = np.random.default_rng(seed)
        self.dropped = 0

    def apply(self, data, t_sim):
        keep = self.rng.random(len(data)) >= self.rate
        self.dropped += int(len(data) - keep.sum())
        return bytes(np.frombuffer(data, np.uint8)[keep])


class InsertBytes(Fault):
    """After each byte, inserts a random byte with probability `rate` (seeded)."""

    def __init__(self, rate, seed=0):
        self.rate = float(rate)
        self.rng = np.random.default_rng(seed)
        self.inserted = 0

    def apply(self, data, t_sim):
        extra = self.rng.random(len(data)) < self.rate
        if not extra.any():
            return data
        out = bytearray()
        for byte, add in zip(data, extra):
            out.append(byte)
            if add:
                out.append(int(self.rng.integers(256)))
                self.inserted += 1
        return bytes(out)


class Silence(Fault):
    """Swallows every byte delivered inside the windows `(start, duration)` of simulated
    time (seconds). `open(t_sim, duration)` adds a window; `duration = None` (a
    disconnect) lasts until `close(t_sim)`."""

    def __init__(self, windows=()):
        self.windows = [tuple(w) for w in windows]
        self.swallowed = 0

    def open(self, t_sim, duration=None):
        self.windows.append((t_sim, float("inf") if duration is None else duration))

    def close(self, t_sim):
        self.windows = [(s, min(d, max(0.0, t_sim - s))) for s, d in self.windows]

    def apply(self, data, t_sim):
        if any(s <= t_sim < s + d for s, d in self.windows):
            self.swallowed += len(data)
            return b""
        return data


# --- the command line (ledl sim) -------------------------------------------------------


def rate(text):
    value = float(text)
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError("a probability between 0 and 1")
    return value


def window(text):
    try:
        at, ms = text.split(":")
        return float(at), float(ms) / 1000
    except ValueError:
        raise argparse.ArgumentTypeError("AT:MS, e.g. 12.5:300") from None


def add_arguments(parser):
    """The line-fault options; returns their group (server.py adds its own to it)."""
    group = parser.add_argument_group("faults on the line (seeded by --fault-seed)")
    for name, what in (("ber", "bit error rate"), ("drop", "probability a byte is lost"),
                       ("insert", "probability of a spurious byte after a byte"),
                       ("burst", "probability a byte starts an error burst")):
        group.add_argument(f"--{name}", type=rate, default=0.0, metavar="P",
                           help=f"{what}, both directions")
        for d in ("to-host", "to-logger"):
            group.add_argument(f"--{name}-{d}", type=rate, metavar="P",
                               help=f"{what}, {d.replace('-', ' ')} only")
    group.add_argument("--burst-length", type=int, default=8, metavar="BYTES")
    group.add_argument("--silence", type=window, action="append", default=[],
                       metavar="AT:MS", help="the line goes dead for MS milliseconds at "
                       "AT simulated seconds after serving starts (repeatable)")
    group.add_argument("--fault-seed", type=int, default=1)
    return group


def from_args(args, direction):
    """The Fault list for one direction ('to_host' or 'to_logger') from parsed options."""
    seed = args.fault_seed * 2 + (direction == "to_logger")
    makers = {"ber": BitErrors, "drop": DropBytes, "insert": InsertBytes}
    out = []
    for i, name in enumerate(("ber", "drop", "insert", "burst")):
        specific = getattr(args, f"{name}_{direction}")
        value = getattr(args, name) if specific is None else specific
        if value:
            if name == "burst":
                out.append(Bursts(value, args.burst_length, seed=seed * 10 + i))
            else:
                out.append(makers[name](value, seed=seed * 10 + i))
    if args.silence:
        out.append(Silence(args.silence))
    return out
