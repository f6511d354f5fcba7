"""One BLAS thread for the command's small arrays, unless the user chose a number."""

from __future__ import annotations

import os

__all__ = ["BLAS_THREAD_VARIABLES", "one_blas_thread"]

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""The environment variables that set the BLAS libraries' thread counts (numpy's, SciPy's and
CasADi's OpenBLAS read the first two when they load)."""


def one_blas_thread() -> None:
    """Set :data:`BLAS_THREAD_VARIABLES` to 1 where they are not set, for this process (when
    called before numpy and CasADi load) and the processes it starts (Dask's workers, the
    notebooks' kernels).

    The arrays here are small: with OpenBLAS's default threads (one per core) its idle threads
    spin beside the main one. mocap-rectangle's 30 s mission took 16.2-16.4 s of CPU and
    14.2-14.5 s of wall time with them against 11.1 s and 11.1 s with one thread (two runs
    each, alone on the 2-core machine); ``optimize mocap-rectangle --runs 5 --duration 30
    --no-figures``: 86.0 s of CPU and 73.9 s of wall time against 67.7 s and 67.8 s.

    Examples
    --------
    >>> import os
    >>> one_blas_thread()
    >>> all(os.environ.get(name) for name in BLAS_THREAD_VARIABLES)
    True
    """
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
