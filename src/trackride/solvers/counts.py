"""What an integrator did in a run: its work, and the events it located (every engine returns one)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["RunCounts"]


@dataclass
class RunCounts:
    """The counts of one integration.

    ``rhs_evaluations`` right-hand sides evaluated, ``steps`` accepted and ``rejected_steps``
    rejected by the error control, ``events_located`` the kinks of the force laws the steps were
    cut at (:mod:`trackride.physics.switches`), ``event_cuts`` the trial steps given up to end one
    on a kink, and ``events`` the logged ones, (k, 2): time [s] and switching-function index
    (empty unless a log was asked for).
    """

    rhs_evaluations: int = 0
    steps: int = 0
    rejected_steps: int = 0
    events_located: int = 0
    event_cuts: int = 0
    grazes: int = 0
    events: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def __iadd__(self, other: "RunCounts") -> "RunCounts":
        self.rhs_evaluations += other.rhs_evaluations
        self.steps += other.steps
        self.rejected_steps += other.rejected_steps
        self.events_located += other.events_located
        self.event_cuts += other.event_cuts
        self.grazes += other.grazes
        self.events = np.concatenate([self.events, other.events])
        return self
