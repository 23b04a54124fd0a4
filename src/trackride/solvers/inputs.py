"""Ground inputs of a run: each wheel's base input at knots shared by all wheels.

Wheel i, at ``x_i`` forward of the reference point (the CG of a vehicle; 0 for one
station), on profile ``z_i`` (the left or right track), sees (docs/vehicle.md, Sect. 7.1)

    Y_i(t) = z_i(start + x_i + v t) - z_i(start + x_i)

Each Y_i is piecewise linear with kinks where the wheel passes a profile point. The knots
``T`` are the union of every wheel's kink times over [0, duration] (times closer than
1e-9 s merged), so every input is exactly linear between consecutive knots and the
integrators can step knot to knot.
"""

from __future__ import annotations

import numpy as np

from ..errors import TerrainError

__all__ = ["ground_inputs", "rates_before", "MERGE_S"]

#: Knot times closer than this [s] are merged (kink error of order slope jump x 1e-9 s).
MERGE_S = 1e-9


def ground_inputs(profiles, offsets_m, speed_mps, duration_s, start_m):
    """(T [s] (K,), W [m] (K, N)) for wheels on ``profiles`` (one per wheel) at ``offsets_m`` [m]."""
    times = [np.array([0.0, duration_s])]
    for prof, x in zip(profiles, offsets_m):
        a = start_m + x
        try:
            prof.check_run(speed_mps, duration_s, a)
        except TerrainError as exc:
            if x != 0.0:
                raise TerrainError(f"{exc} (the wheel {x:+g} m from the CG starts at {a:g} m)") from None
            raise
        end = a + speed_mps * duration_s
        inside = prof.distance_m[(prof.distance_m > a) & (prof.distance_m < end)]
        times.append((inside - a) / speed_mps)
    T = np.unique(np.concatenate(times))
    T = T[(T >= 0.0) & (T <= duration_s)]
    keep = np.concatenate([[True], np.diff(T) > MERGE_S])
    T = T[keep]
    T[-1] = duration_s
    W = np.empty((T.size, len(profiles)))
    for i, (prof, x) in enumerate(zip(profiles, offsets_m)):
        a = start_m + x
        W[:, i] = prof.elevation(a + speed_mps * T) - prof.elevation(a)
    return T, W


def rates_before(T, W, t):
    """The ground inputs' rates dW/dt [m/s] (N,) at time ``t`` [s] from the knots (T (K,), W (K, N)): the slope of
    the knot interval that ends at or contains ``t`` (a step that ends on a knot took the interval before it). The
    multibody models set each step's inputs at its end time; the lumped integrators step knot to knot on the same
    slopes."""
    k = int(np.clip(np.searchsorted(T, t, side="left") - 1, 0, T.size - 2))
    return (W[k + 1] - W[k]) / (T[k + 1] - T[k])
