"""What every report worker needs before its first log, done once by the fork server so the workers it
forks start warm: torch, numba with its compiler context loaded, the analysis pipeline, the importers,
matplotlib's Agg and the pages.

Without it each worker imported torch and numba and loaded numba's context (for its first compiled kernel)
itself: seconds of CPU per worker, paid again for every extra process, and in full on a busy machine.

The BLAS and OpenMP pools get one thread per worker, as torch does (`batch._single_threaded_torch`): the
workers fill the cores already, and N workers each with an N-thread pool that spins waiting for work is
N² busy threads on N cores. Set here, before numpy, scipy and torch are first imported in the fork server;
with it nothing here starts a thread, as a process that forks must not have one.
"""

# ruff: noqa: E402 - the thread variables must be set before numpy and torch are imported

from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import numba  # noqa: F401 - imported for the workers
import torch  # noqa: F401 - imported for the workers

# The modules the per-log task imports, as the workers will find them:
import brec_inspect.importers.builtin
import brec_inspect.models.library
import brec_inspect.pipeline
import brec_inspect.reports.batch
import brec_inspect.reports.figure
import brec_inspect.reports.page  # noqa: F401 - the names above are bound only for the workers


def _load_numba_context() -> None:
    """Numba's CPU target context: most of what loading the first compiled kernel from its cache costs."""
    try:
        from numba.core.registry import cpu_target

        cpu_target.target_context.refresh()
    except (ImportError, AttributeError):  # a numba without this layout: each worker loads it on first use
        pass


_load_numba_context()
