"""Which channels are analysed together for the structural modes: by what they measure.

The Light Eagle's gauges sit where its mode families show (seed Fig. 1, Table 4): the two
wing gauges at the lift wires see the wing's symmetric modes in their sum and the
antisymmetric ones in their difference, the tail-boom gauges the boom's up-down and
sideways bending. Each family is identified on its own, with the gyro on the axis it
moves (roll, pitch, yaw), so one identification holds a few modes instead of ten
heavily damped ones that overlap (measured on the simulator: 2-3 of its modes within
3 % and 40 % from all six channels at once, 3-4 from the four families).

    wing symmetric       rwing + lwing
    wing antisymmetric   rwing - lwing, the roll-rate gyro
    tail boom up-down    tail_up, the pitch-rate gyro
    tail boom sideways   tail_side, the yaw-rate gyro

A flight with one wing gauge analyses it with the roll gyro as "wing"; a gyro whose
family has no gauge joins no group.
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Group:
    name: str
    combos: tuple                 # per column: ((channel, coefficient), ...)

    def columns(self, channels):
        """(n, columns) of the combinations, from {name: array}."""
        return np.column_stack([sum(k * channels[c] for c, k in combo)
                                for combo in self.combos])

    def seen_by(self, shape, share):
        """The channels behind the columns whose |shape| is >= share of the largest."""
        mag = np.abs(shape)
        out = []
        for combo, m in zip(self.combos, mag):
            if m >= share * mag.max():
                out += [c for c, _ in combo if c not in out]
        return out


def channel_groups(names, axes):
    """The groups a flight with these channels (and gyro axes) can form."""
    gyro = {axes.get(n): n for n in names if n.startswith("gyro")}

    def with_gyro(cols, axis):
        return tuple(cols) + ((((gyro[axis], 1.0),),) if axis in gyro else ())

    out = []
    if "rwing" in names and "lwing" in names:
        out.append(Group("wing symmetric", (((("rwing", 1.0), ("lwing", 1.0))),)))
        out.append(Group("wing antisymmetric",
                         with_gyro([(("rwing", 1.0), ("lwing", -1.0))], "x")))
    else:
        wing = [n for n in ("rwing", "lwing") if n in names]
        if wing:
            out.append(Group("wing", with_gyro([((wing[0], 1.0),)], "x")))
    if "tail_up" in names:
        out.append(Group("tail boom up-down", with_gyro([(("tail_up", 1.0),)], "y")))
    if "tail_side" in names:
        out.append(Group("tail boom sideways", with_gyro([(("tail_side", 1.0),)], "z")))
    return out
