"""trackride: ride dynamics of a tracked-vehicle road-wheel station on a trailing arm with a
hydro-gas strut (Banerjee, Balamurugan and Krishna Kumar, non-linear state-space single
station model, and its exact counterpart).

Units are SI throughout (rad for angles); degrees appear only in station files and
on the command line, in names that say so.
"""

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
from .station import Station, load_station
from .terrain import Profile, load_terrain
from .simulation import Result, SeriesRangeWarning, simulate

__version__ = "0.1.0"

__all__ = [
    "Station",
    "load_station",
    "Profile",
    "load_terrain",
    "simulate",
    "Result",
    "SeriesRangeWarning",
    "TrackrideError",
    "ParameterError",
    "TerrainError",
    "EquilibriumError",
    "SimulationError",
    "GasVolumeExhaustedError",
    "KinematicsError",
    "SolverError",
]
