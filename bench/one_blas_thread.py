"""One BLAS / OpenMP thread for a benchmark's process: each bench script imports this first,
before numpy loads, so that its timings are of one core (``import one_blas_thread  # noqa: F401``).

Where numpy already runs (a test importing a bench script for its random plans) the variables
could change nothing of this process's BLAS, only the environment of its later subprocesses,
so they are left alone there. (A helper, not a benchmark.)
"""
import os
import sys

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
               "VECLIB_MAXIMUM_THREADS", "BLIS_NUM_THREADS")

if "numpy" not in sys.modules:
    for _var in THREAD_VARS:
        os.environ[_var] = "1"
