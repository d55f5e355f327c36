"""What every report worker needs before its first log, imported once by the fork server so the workers it
forks start warm: torch, numba, the analysis pipeline, the importers, matplotlib's Agg and the pages.

Without it each worker imported torch and numba itself (seconds of CPU per worker, paid again for every
extra process, and in full on a busy machine). Only imports that start no thread belong here (a fork server
forks from this process; numpy's one BLAS thread was there before): numba's compiler context, which starts
one, is left for each worker to load with its first kernel.
"""

from __future__ import annotations

import numba  # noqa: F401 - imported for the workers
import torch  # noqa: F401 - imported for the workers

# The modules the per-log task imports, as the workers will find them:
import brec_inspect.importers.builtin
import brec_inspect.models.library
import brec_inspect.pipeline
import brec_inspect.reports.batch
import brec_inspect.reports.figure
import brec_inspect.reports.page  # noqa: F401 - the names above are bound only for the workers
