"""What every report worker needs before its first log, done once by the fork server so the workers it
forks start warm: the modules the per-log task imports (the pipeline, the importers, every recognizer's
module as a library load would import it, the figure and the pages) and numba with its compiler context.

The recognizers are imported through the registry, by the modules a library names, not by the libraries
behind them: whatever a recognizer needs (NumPy, SciPy, torch) comes with it, and nothing it does not.

The BLAS and OpenMP pools get one thread per worker: the workers fill the cores already, and N workers
each with an N-thread pool that spins waiting for work is N² busy threads on N cores. Set here, before
numpy, scipy or any other native library is first imported in the fork server; with it nothing here
starts a thread, as a process that forks must not have one.
"""

# ruff: noqa: E402 - the thread variables must be set before numpy and its kin are imported

from __future__ import annotations

import importlib
import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

# The modules the per-log task imports, as the workers will find them:
import brec_inspect.importers.builtin
import brec_inspect.models.library
import brec_inspect.pipeline
import brec_inspect.reports.batch
import brec_inspect.reports.figure
import brec_inspect.reports.page
import brec_inspect.reports.truth  # noqa: F401 - the names above are bound only for the workers
from brec_inspect.models import registry


def _import_recognizers() -> None:
    """Every recognizer's module, as loading a library imports the ones it holds."""
    for entry in registry.ENTRIES:
        importlib.import_module(entry.module)


def _load_numba_context() -> None:
    """Numba's CPU target context: most of what loading the first compiled kernel from its cache costs."""
    try:
        from numba.core.registry import cpu_target

        cpu_target.target_context.refresh()
    except (ImportError, AttributeError):  # a numba without this layout: each worker loads it on first use
        pass


_import_recognizers()
_load_numba_context()
