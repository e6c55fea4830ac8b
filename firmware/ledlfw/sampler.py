# The 200 Hz timer callback: read every channel, filter, and every `oversample` ticks
# put one frame into the frame queue.
#
# Runs in interrupt context on the board: integers only, no allocation, no floats
# (tests/firmware/test_sampler.py proves it under micropython.heap_lock()).
# Frame k is the filter output at oversample tick oversample*k of the flight, so it
# belongs to t0 + k / rate. A frame any of whose oversamples could not be read is not
# queued: its index is skipped and the recorder writes a GAP event.
import micropython
import array
from ledlfw.filter import filter_init, filter_step, decimate


class Sampler:
    """`adc.read()` converts the inputs the channel table uses and returns where in
    `adc.buf` this tick's words are (one uint16 per ADC input), or -1 if it failed."""

    def __init__(self, adc, inputs, oversample, queue):
        self.adc = adc
        self.read = adc.read  # bound once: the callback runs 200 times a second
        self.buf = adc.buf
        self.inputs = bytearray(inputs)  # channel c reads ADC input inputs[c]
        self.n = len(inputs)
        self.oversample = oversample
        self.queue = queue
        self.state = array.array("i", bytes(4 * self.n))
        self.running = False
        self.fresh = True
        self.phase = 0  # oversample ticks since the last frame
        self.frame = 0  # index of the next frame
        self.failed = False  # an oversample of the current frame could not be read
        self.gaps = 0  # frames not taken (ADC failures and a full queue)

    def begin(self):
        """Arm for a new flight; sampling starts at the next tick (frame 0)."""
        self.fresh = True
        self.phase = 0
        self.frame = 0
        self.failed = False
        self.running = True

    def end(self):
        self.running = False

    @micropython.native
    def tick(self, _timer=None):
        if not self.running:
            return
        pos = self.read()
        if pos >= 0:
            if self.fresh:
                filter_init(self.state, self.buf, pos, self.inputs, self.n)
                self.fresh = False
            else:
                filter_step(self.state, self.buf, pos, self.inputs, self.n)
        else:
            self.failed = True
        phase = self.phase
        if phase == 0:
            self._emit()
        phase += 1
        self.phase = 0 if phase == self.oversample else phase

    @micropython.native
    def _emit(self):
        q = self.queue
        slot = q.free_slot()
        if self.failed or self.fresh or slot < 0:
            self.gaps += 1
            if slot < 0:
                q.dropped += 1
        else:
            decimate(q.samples, slot * self.n, self.state, self.n)
            q.commit(self.frame)
        self.failed = False
        self.frame += 1
