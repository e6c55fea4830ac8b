"""The logger's filter and decimation re-implemented from docs/FORMAT.md ("Sampling") in
numpy, independently of the firmware: what a downloaded flight must equal, bit for bit,
given the counts the simulator fed the ADC."""
import numpy as np


def reference_samples(counts, oversample=10):
    x = np.clip(counts.astype(np.int64), 0, 4095) << 12
    y = x[0].copy()
    out = [(y + 2048) >> 12]
    for i in range(1, len(x)):
        y = y + (((x[i] - y) * 37) >> 8)
        if i % oversample == 0:
            out.append((y + 2048) >> 12)
    return np.array(out, dtype=np.int16)
