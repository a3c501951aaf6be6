"""BLAS/OpenMP threads, set deliberately: one by default.

The mechanics' products are small (L = 36: 37 × 111 Legendre blocks, FFTs of 224
points); threaded BLAS on them adds contention, not speed. Measured on the 2-core
machine: ``spharm-mech simulate`` on the aligned BDTNP embryo took 130 s with OpenBLAS's
default threads while one other process ran, 63 s with one thread (issue 10). So the
command line and the workflow scripts call :func:`limit_threads` at their entry:

* the count is, in order: the caller's value (``spharm-mech --threads N``, a rule's
  ``threads:``), else the environment variable ``SPHARM_MECH_THREADS``, else 1;
* it is applied both ways: the usual environment variables (for libraries not loaded
  yet, and child processes) and :mod:`threadpoolctl` (for the BLAS/OpenMP already loaded
  with numpy/scipy).
"""

from __future__ import annotations

import os

from spharm_mech.errors import InputError

#: Environment variable overriding the default of one thread.
THREADS_ENV = "SPHARM_MECH_THREADS"
#: Variables read by OpenBLAS, MKL, OpenMP, Accelerate and numexpr when they load.
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


def thread_count(requested: int | str | None = None) -> int:
    """The number of threads to use: ``requested``, else ``$SPHARM_MECH_THREADS``, else 1.

    Raises
    ------
    InputError
        If the value is not an integer >= 1 (naming where it came from).
    """
    where = "--threads"
    if requested is None:
        requested = os.environ.get(THREADS_ENV) or None
        where = THREADS_ENV
    if requested is None:
        return 1
    try:
        n = int(requested)
    except (TypeError, ValueError):
        raise InputError(f"{where}: threads must be an integer >= 1, got {requested!r}") from None
    if n < 1:
        raise InputError(f"{where}: threads must be an integer >= 1, got {n}")
    return n


def limit_threads(requested: int | str | None = None) -> int:
    """Limit BLAS/OpenMP to :func:`thread_count` threads for the rest of the process.

    Returns
    -------
    int
        The count applied.
    """
    n = thread_count(requested)
    for name in THREAD_VARIABLES:
        os.environ[name] = str(n)
    os.environ[THREADS_ENV] = str(n)
    import numpy  # noqa: F401  (loads the BLAS, so threadpoolctl sees it)
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=n)  # called, not entered: stays in force
    return n


def blas_threads() -> dict[str, int]:
    """Threads of each loaded BLAS/OpenMP library (``{internal_api: num_threads}``)."""
    from threadpoolctl import threadpool_info

    return {info["internal_api"]: int(info["num_threads"]) for info in threadpool_info()}
