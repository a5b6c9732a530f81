"""mm_sim: scenarios, the in-process team run, the node graph and its launcher, the bag writer, the mm CLI.

Deterministic numerics: a multi-threaded BLAS sums in an order that depends on how its threads were
scheduled (measured: two graph runs of two_mm_beam differed by 1e-12 m once a CPU-burning process ran beside
them).  The graph and the in-process run therefore use one BLAS thread.  This is set here, before numpy is
first imported by ``mm`` and the node executables; a program that imports numpy before mm_sim keeps its own
BLAS threads (and may then differ from the graph in the last digits).
"""

import os as _os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
