"""ledl host tools."""
import os

# One BLAS thread unless the user says otherwise (set before numpy loads): ledl's matrix
# products are small, and the debrief renders in a worker per core, so OpenBLAS's own
# threads only wait on each other. Measured on this 2-core machine, the sweeps' spectra
# of a debrief page: 1.28 s of CPU threaded against 0.09 s on one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
