# Frames from the sampler (timer context) to the recorder (main loop).
#
# Contract: one writer (Sampler.tick, possibly a hard interrupt) and one reader (the main
# loop). The writer only advances `head`, the reader only advances `tail`; slots are
# preallocated, so pushing allocates nothing. When the queue is full the newest frame is
# dropped and counted; the reader sees the jump in frame indices and records a gap.
import micropython
import array


class FrameQueue:
    def __init__(self, n_channels, depth):
        self.n_channels = n_channels
        self.depth = depth
        self.samples = array.array("H", bytes(2 * n_channels * depth))
        self.frame = array.array("I", bytes(4 * depth))
        self.head = 0  # written by the sampler
        self.tail = 0  # written by the reader
        self.dropped = 0  # frames lost because the queue was full

    def clear(self):
        self.tail = self.head

    @micropython.native
    def free_slot(self):
        """Slot index the writer may fill, or -1 when full."""
        nxt = self.head + 1
        if nxt == self.depth:
            nxt = 0
        if nxt == self.tail:
            return -1
        return self.head

    @micropython.native
    def commit(self, frame_index):
        h = self.head
        self.frame[h] = frame_index
        h += 1
        if h == self.depth:
            h = 0
        self.head = h

    def __len__(self):
        n = self.head - self.tail
        return n + self.depth if n < 0 else n

    def pop(self):
        """Slot index of the oldest frame (still readable), or -1. Call release() after."""
        if self.tail == self.head:
            return -1
        return self.tail

    def release(self):
        t = self.tail + 1
        self.tail = 0 if t == self.depth else t
