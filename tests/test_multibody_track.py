"""The track as a system in the Exudyn multibody vehicle (docs/track.md, "The three-way check"): the lossy contact
and the belt built on the multibody mechanism, held against the lumped exact model that carries them.

Each dynamic check runs the multibody vehicle once (1 s of tests/data/belt-3x2.toml as built, on the 2-in course
at 20 km/h with the 4-in course on the right) and asks that its difference from the lumped exact vehicle be well
inside what each part of the track system changes in the lumped vehicle: a missing or wrong part would move the
multibody run by about that much. The bounds are half those changes (the measured ratios are 0.01-0.34, the rest
being finite rotations and the integrator's error; docs/track.md gives the figures)."""

import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import trackride as tr
from trackride.analysis import metrics
from trackride.errors import ParameterError
from trackride.models import build_model
from trackride.physics.laws import TabulatedContact
from trackride.params.vehicle import vehicle_from_mapping

pytest.importorskip("exudyn")

from trackride.models.multibody_vehicle import MultibodyVehicle  # noqa: E402

DATA = Path(__file__).parent / "data"
RUN = dict(speed_kmh=20.0, duration_s=1.0, start_m=100.0, terrain_right="rms-course-4in")
SIGNALS = ("bounce_acceleration_mps2", "driver_acceleration_mps2", "pitch_acceleration_radps2")


def belt_vehicle(part="all", contact=None, tensioner=None):
    """tests/data/belt-3x2.toml, ``part`` "all" or "contact" (its contact alone), with changes to its contact and
    tensioner tables."""
    table = tomllib.loads((DATA / "belt-3x2.toml").read_text())["vehicle"]
    track = table["track"]
    track["contact"].update(contact or {})
    track["tensioner"].update(tensioner or {})
    if part == "contact":
        table["track"] = {"contact": track["contact"]}
    return vehicle_from_mapping(table, "belt-3x2", DATA)


def lumped(v):
    model = build_model("exact", v, lever="mechanism", gravity=True, contact="unilateral", geometry="as-built")
    return tr.simulate(v, "rms-course-2in", model=model, **RUN)


def multibody(v):
    return tr.simulate(v, "rms-course-2in", model="multibody", geometry="as-built", contact="unilateral", step_s=1e-3,
                       **RUN)


def nrms(a, b):
    return {k: metrics.compare(a[k], b[k])["nrms_difference"] for k in SIGNALS}


def check_within_half_of_each_part(mb, reference, without):
    off = nrms(mb, reference)
    for name, run in without.items():
        effect = nrms(run, reference)
        for k in SIGNALS:
            assert off[k] < 0.5 * effect[k], (name, k, off[k], effect[k])


def test_the_multibody_vehicle_carries_the_lossy_contact():
    """The contact's damper in the multibody vehicle reads the ground's rate (the multibody run gets it from the
    same knots as the lumped engines): without the damper the run would move by its effect (nrms 0.054-0.067 off the
    lumped run, against 0.005-0.012 measured), with the ground's rate dropped by more (0.077-0.097)."""
    v = belt_vehicle("contact")
    m = MultibodyVehicle(v, contact="unilateral", step_s=1e-3, geometry="as-built")
    eq = v.equilibrium_for("mechanism", "as-built")
    assert np.allclose(m.static.track_load_n, [e.track_load_n for e in eq.stations], rtol=1e-9, atol=0.0)
    with pytest.raises(ParameterError, match="rates_of_t"):  # the damper needs the ground's rate: never dropped
        m.run(lambda t: np.zeros(m.n), 0.01)
    check_within_half_of_each_part(multibody(v), lumped(v),
                                   {"no contact damping": lumped(belt_vehicle("contact", {"damping_ns_per_m": 0.0}))})


def test_the_multibody_vehicle_carries_the_belt():
    """The belt's moments on the arms from the belt's kernel at the multibody wheels' places, its riding mass in the
    hull, the damped tensioner: the static rest is the lumped statics' with the belt's static moment in each arm's
    balance (the belt turns the arms by 1.8-4.1 deg there), and the run follows the lumped vehicle well inside what
    the belt, the tensioner's damping and the contact's damping each change."""
    v = belt_vehicle()
    m = MultibodyVehicle(v, contact="unilateral", step_s=1e-3, geometry="as-built")
    eq = v.equilibrium_for("mechanism", "as-built")
    bare = v.without_track_system().equilibrium_for("mechanism", "as-built")
    phi = np.array([e.phi_st_rad for e in eq.stations])
    assert np.abs(phi - [e.phi_st_rad for e in bare.stations]).max() > math.radians(1.0)  # the belt's static moment
    assert np.abs(m.static.phi_st_rad - phi).max() < 1e-9
    assert abs(m.static.pitch_rad - eq.pitch_rad) < 1e-9
    assert m.hull_mass_kg == pytest.approx(v.riding_mass_kg, rel=1e-15)
    assert m.inertia_kgm2[:2] == pytest.approx((v.riding_roll_inertia_kgm2, v.riding_pitch_inertia_kgm2), rel=1e-15)
    check_within_half_of_each_part(multibody(v), lumped(v), {
        "no belt": lumped(belt_vehicle("contact")),
        "no tensioner damping": lumped(belt_vehicle(tensioner={"damping_ns_per_m": 0.0})),
        "no contact damping": lumped(belt_vehicle(contact={"damping_ns_per_m": 0.0})),
    })


def test_a_tabulated_contact_and_the_paper_track_are_refused():
    """Vehicle files refuse a tabulated contact (its statics are not built); one built in code is refused here."""
    v = belt_vehicle()
    table = TabulatedContact((0.0, 0.01, 0.02), (0.0, 1.0e4, 2.5e4), 1.0e3)
    tabulated = replace(v, track_system=replace(v.track_system, contact=table))
    with pytest.raises(ParameterError, match="TabulatedContact"):
        MultibodyVehicle(tabulated, contact="unilateral", geometry="as-built")
    with pytest.raises(ParameterError, match="contact = 'bilateral'"):
        MultibodyVehicle(belt_vehicle(), contact="bilateral", geometry="as-built")
    with pytest.raises(ParameterError, match="geometry = 'physical'"):
        MultibodyVehicle(belt_vehicle(), contact="unilateral", geometry="physical")
