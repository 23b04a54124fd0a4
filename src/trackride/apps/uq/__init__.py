"""Uncertainty quantification of ride limits and ride metrics: ``trackride uq`` (docs/uq.md).

:func:`load_uq_study` reads a ``[uq]`` study file; :func:`run_uq` runs it on Dask
(resumable) and writes ``DIR/results/``.
"""

from .runner import run_uq
from .study import load_uq_study, uq_study_from_mapping

__all__ = ["run_uq", "load_uq_study", "uq_study_from_mapping"]
