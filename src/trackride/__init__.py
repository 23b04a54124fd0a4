"""trackride: ride dynamics of tracked vehicles with trailing-arm hydro-gas suspension.

The non-linear state-space single-station model of Banerjee, Balamurugan and Krishna Kumar
(Eq. 20), its exact counterpart and an independent multibody model, for one road-wheel
station or a whole vehicle (hull bounce, pitch and roll on N stations a side); terrain,
ride metrics (ISO 2631-1, absorbed power, shock) and ride-limit speeds.

Units are SI throughout (rad for angles); degrees appear only in station files and on
the command line, in names that say so. Importing trackride is light: plotting, Dask,
Exudyn and scipy.signal load when first used.
"""

from __future__ import annotations

from .errors import (
    EquilibriumError,
    GasVolumeExhaustedError,
    KinematicsError,
    ParameterError,
    SimulationError,
    SolverError,
    TerrainError,
    TrackrideError,
)

__version__ = "0.2.0"

_LAZY = {
    "Station": ("params.station", "Station"),
    "load_station": ("params.station", "load_station"),
    "Vehicle": ("params.vehicle", "Vehicle"),
    "load_vehicle": ("params.vehicle", "load_vehicle"),
    "Profile": ("terrain.profile", "Profile"),
    "load_terrain": ("terrain.profile", "load_terrain"),
    "simulate": ("solvers.simulate", "simulate"),
    "simulate_many": ("solvers.batch", "simulate_many"),
    "simulate_ground": ("solvers.simulate", "simulate_ground"),
    "rerun": ("solvers.simulate", "rerun"),
    "Result": ("solvers.result", "Result"),
    "SeriesRangeWarning": ("solvers.simulate", "SeriesRangeWarning"),
    "UnderResolvedWarning": ("solvers.simulate", "UnderResolvedWarning"),
    "ConvergenceWarning": ("solvers.simulate", "ConvergenceWarning"),
    "build_model": ("models", "build_model"),
    "iso8608_two_track": ("terrain.two_track", "iso8608_two_track"),
    "TrackSpec": ("terrain.envelope", "TrackSpec"),
    "load_controller": ("control", "load_controller"),
    "StateSpaceModel": ("models", "StateSpaceModel"),
    "ExactModel": ("models", "ExactModel"),
}

__all__ = sorted(list(_LAZY) + [
    "TrackrideError", "ParameterError", "TerrainError", "EquilibriumError", "SimulationError",
    "GasVolumeExhaustedError", "KinematicsError", "SolverError", "__version__",
])


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'trackride' has no attribute {name!r}")


def __dir__():
    return __all__
