"""Imported first by the benchmark's scripts, before numpy: one BLAS, OpenMP and numba thread per
process (their matrices are small and dense, and two worker processes share the machine's two cores).
A value already set in the environment is kept."""
import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
