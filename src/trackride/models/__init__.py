"""Single-station models, by name: ``state-space`` (Eq. 20), ``exact`` and ``multibody`` (Exudyn)."""

from __future__ import annotations

from ..errors import ParameterError
from .base import SERIES_RANGE_RAD, STATE_LABELS, StationModel
from .exact import ExactModel
from .state_space import StateSpaceModel

__all__ = ["MODELS", "MODEL_NAMES", "build_model", "StationModel", "StateSpaceModel", "ExactModel", "STATE_LABELS", "SERIES_RANGE_RAD"]

MODELS = {"state-space": StateSpaceModel, "exact": ExactModel}
#: Every model name accepted by :func:`trackride.simulate` (the multibody model runs in Exudyn).
MODEL_NAMES = ("state-space", "exact", "multibody")


def build_model(name, station, *, series_terms=5, **options):
    """The model called ``name`` for ``station``; ``series_terms`` applies to the state-space model."""
    if name not in MODELS:
        raise ParameterError(f"model = {name!r}: allowed values are {', '.join(MODELS)}")
    if name == "state-space":
        return StateSpaceModel(station, series_terms=series_terms, **options)
    return MODELS[name](station, **options)
