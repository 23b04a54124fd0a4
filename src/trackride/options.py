"""The options of a run, defined once: :func:`trackride.simulate` validates against them and the
command line builds its flags from them, so the two cannot drift.

Each :class:`Option` has a name, a kind (``choice``, ``bool``, ``int``, ``float``), its default,
the allowed range or choices, the models it applies to, and its help text with the unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError

__all__ = ["Option", "MODEL_OPTIONS", "RUN_OPTIONS", "check_option", "RTOL_RANGE", "CONTACT_MODES", "LEVER_MODES",
           "CONVERGENCE_WARN", "GEOMETRIES_LUMPED"]

#: Allowed relative tolerances of the integrators: looser than 1e-3 the error control no longer
#: keeps the wheel-hop mode (tested: rtol 0.1 gave false dead-point stops), tighter than 1e-12 it
#: fights rounding in double precision.
RTOL_RANGE = (1e-12, 1e-3)
#: Track contact laws and strut lever readings (physics.laws and statics use these).
CONTACT_MODES = ("bilateral", "unilateral")
LEVER_MODES = ("constant", "mechanism")
#: The lumped models' geometries (the multibody vehicle has these and "physical", its pivots at the CG's height).
GEOMETRIES_LUMPED = ("notes", "as-built")


@dataclass(frozen=True)
class Option:
    name: str
    kind: str
    default: object
    help: str
    models: tuple = ("state-space", "exact", "multibody")
    choices: tuple = ()
    low: float | None = None
    high: float | None = None

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")


MODEL_OPTIONS = {
    o.name: o
    for o in (
        Option("series_terms", "int", 5, "Terms of the binomial series K(phi_l) of Eq. (11) (state-space model).",
               models=("state-space",), low=1, high=40),  # at most physics.assembly.MAX_TERMS
        Option("contact", "choice", "bilateral", "Track contact: the paper's linear spring (bilateral), or unilateral "
               "(lift-off).", choices=CONTACT_MODES),
        Option("stops", "bool", True, "Rebound and bump stops (elastic)."),
        Option("lever", "choice", "constant", "Strut lever: the paper's constant L_o, or the mechanism's f1(phi) "
               "(the multibody model's own).", choices=LEVER_MODES, models=("state-space", "exact")),
        Option("gravity", "bool", False, "Restore the gravity terms the paper drops (the multibody model always "
               "has gravity).", models=("state-space", "exact")),
        Option("track_model", "choice", None, "How the wheel and track filter the ground: point follower, rigid "
               "wheel envelope, shoe bridging, fixed footprint (parameters from the station's [track] table; "
               "default: its model, else point).", choices=("point", "wheel", "shoes", "fixed-footprint"),
               models=("state-space", "exact", "multibody")),
        Option("step_s", "float", 5e-4, "Multibody model: generalized-alpha time step [s].", models=("multibody",),
               low=1e-6, high=0.1),
        Option("link_mass_kg", "float", 1e-4, "Multibody model: mass of the connecting rod and of the piston [kg].",
               models=("multibody",), low=1e-8, high=1e3),
        Option("geometry", "choice", "notes", "Vehicle geometry: the conventions of docs/vehicle.md (notes: contact "
               "under the static wheel point, static lever arms, no wheel height below the CG, the equations about a "
               "level static pose) or the mechanism as built (as-built: contact under the swung wheel, levers turning with "
               "the hull, the static wheels the vehicle's cg_height_m below the CG, the static attitude; physical, the "
               "multibody vehicle only: the same with its pivots at the CG's height, the error budget's).",
               choices=("notes", "as-built", "physical"),
               models=("state-space", "exact", "multibody")),
        Option("arm_mass_fraction", "float", 0.0, "Multibody model: share of the wheel mass in a uniform arm "
               "(0 = lumped at the wheel centre, the paper's).", models=("multibody",), low=0.0, high=0.999),
    )
}

RUN_OPTIONS = {
    o.name: o
    for o in (
        Option("sample_hz", "float", 1000.0, "Output sample rate [Hz] (at least 2.5 times the model's highest "
               "linear mode).", low=1e-3, high=1e6),
        Option("engine", "choice", "auto", "Integrator of the lumped models: the compiled Dormand-Prince path "
               "(fast), SciPy (the reference), or auto (fast where Numba is installed).",
               choices=("auto", "fast", "scipy"), models=("state-space", "exact")),
        Option("rtol", "float", None, "Relative tolerance of the integrator (default 1e-7 fast, 1e-9 SciPy; "
               f"allowed {RTOL_RANGE[0]:g} to {RTOL_RANGE[1]:g}).", models=("state-space", "exact"),
               low=RTOL_RANGE[0], high=RTOL_RANGE[1]),
        Option("check_convergence", "bool", False, "Rerun at a 100 times tighter tolerance (the multibody model at "
               "half its step) and write each summary figure's relative change into the summary "
               "(numerical_change); warn where any exceeds 0.5 %."),
    )
}

#: The relative change of a summary figure under check_convergence above which a run warns.
CONVERGENCE_WARN = 0.005


def _number(name, value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{name} = {value!r}: must be a number", key=name, value=value)
    return float(value)


def check_option(opt: Option, value):
    """``value`` converted and checked against ``opt`` (ParameterError with key and value otherwise)."""
    name = opt.name
    if value is None:
        return None
    if opt.kind == "choice":
        if value not in opt.choices:
            raise ParameterError(f"{name} = {value!r}: allowed values are {', '.join(opt.choices)}", key=name, value=value)
        return value
    if opt.kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise ParameterError(f"{name} = {value!r}: must be True or False", key=name, value=value)
        return bool(value)
    if opt.kind == "int":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) and not (
                isinstance(value, (float, np.floating)) and float(value).is_integer()):
            raise ParameterError(f"{name} = {value!r}: must be a whole number", key=name, value=value)
        value = int(value)
    else:
        value = _number(name, value)
        if not math.isfinite(value):
            raise ParameterError(f"{name} = {value!r}: must be finite", key=name, value=value)
    if (opt.low is not None and value < opt.low) or (opt.high is not None and value > opt.high):
        raise ParameterError(f"{name} = {value!r}: allowed {opt.low:g} to {opt.high:g}", key=name, value=value)
    return value
