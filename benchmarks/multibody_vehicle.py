"""Wall time per simulated second of the 14-station multibody vehicle (a measurement, not a test).

7 stations a side of ``representative-mbt``, x from +2.4 m to -2.4 m, track width 2.8 m,
M_h = 14 x 3700 kg, I_y = 2.0e5 kg m^2, I_x = 6.0e4 kg m^2, on ``rms-course-2in`` at
20 km/h from 100 m (Y_i(t) = z(start + x_i + v t) - z(start + x_i), one profile for both
sides). Usage: ``PYTHONPATH=src python benchmarks/multibody_vehicle.py [duration_s]``.

``python benchmarks/multibody_vehicle.py budget VEHICLE [duration_s] [amplitude]`` prints the
vehicle error budget (:func:`trackride.apps.report.validate.vehicle_budget`) on
``rms-course-2in`` at 20 km/h from 100 m, its elevations scaled by ``amplitude`` (default
1): a term of second order in the motion shrinks with the amplitude, a first-order one
does not (docs/vehicle.md, "Error budget of the multibody vehicle").

``python benchmarks/multibody_vehicle.py track VEHICLE [duration_s] [geometry]`` times the multibody vehicle with
its track system (docs/track.md: the belt's and the lossy contact's Python loads), with its contact alone and with
the track system folded away (``Vehicle.without_track_system``), on ``rms-course-2in`` at 20 km/h from 100 m with
``rms-course-4in`` on the right (default 1 s, geometry "as-built").
"""

import sys
import time
from types import SimpleNamespace

import numpy as np

import trackride as tr
from trackride.models.multibody_vehicle import MultibodyVehicle


def main(duration_s=2.0, speed_kmh=20.0, start_m=100.0):
    station = tr.load_station("representative-mbt")
    entries = [SimpleNamespace(station=station, x_m=float(x), y_m=y) for x in np.linspace(2.4, -2.4, 7) for y in (1.4, -1.4)]
    vehicle = SimpleNamespace(hull_mass_kg=14 * 3700.0, pitch_inertia_kgm2=2.0e5, roll_inertia_kgm2=6.0e4,
                              gravity_mps2=station.gravity_mps2, stations=entries)
    profile = tr.load_terrain("rms-course-2in")
    x_i = np.array([e.x_m for e in entries])
    v = speed_kmh / 3.6
    z0 = profile.elevation(start_m + x_i)

    def inputs(t):
        return profile.elevation(start_m + x_i + v * t) - z0

    t0 = time.perf_counter()
    model = MultibodyVehicle(vehicle)
    t1, c1 = time.perf_counter(), time.process_time()
    t, out, failure = model.run(inputs, duration_s, 1000.0)
    t2, c2 = time.perf_counter(), time.process_time()
    print(f"14-station multibody vehicle, rms-course-2in, {speed_kmh:g} km/h from {start_m:g} m, {duration_s:g} s simulated")
    print(f"  pivot placement + statics: {t1 - t0:.2f} s wall; run: {t2 - t1:.2f} s wall = "
          f"{(t2 - t1) / duration_s:.2f} s wall per simulated second ({(c2 - c1) / duration_s:.2f} s CPU); failure: {failure}")
    print(f"  RMS bounce acc {np.sqrt(np.mean(out['bounce_acceleration_mps2'] ** 2)):.4f} m/s^2, RMS pitch acc "
          f"{np.sqrt(np.mean(out['pitch_acceleration_radps2'] ** 2)):.4f} rad/s^2, max |roll| {np.abs(out['roll_rad']).max():.1e} rad")


def budget(vehicle, duration_s=5.0, amplitude=1.0):
    from trackride.apps.report.validate import Case, budget_text, vehicle_budget
    from trackride.terrain.profile import Profile

    course = tr.load_terrain("rms-course-2in")
    terrain = course if amplitude == 1.0 else Profile(course.distance_m, amplitude * course.elevation_m,
                                                      name=f"rms-course-2in x {amplitude:g}")
    t0 = time.perf_counter()
    rows = vehicle_budget(tr.load_vehicle(vehicle), Case(f"{terrain.name}-20kmh", terrain, 20.0, duration_s, 100.0))
    print(f"{vehicle}: {duration_s:g} s at 20 km/h, amplitude x {amplitude:g} ({time.perf_counter() - t0:.0f} s wall)")
    print(budget_text(rows))


def track(vehicle, duration_s=1.0, geometry="as-built"):
    from dataclasses import replace

    v = tr.load_vehicle(vehicle)
    variants = {"track system": v, "without track system": v.without_track_system()}
    if v.belt is not None and v.track_system.contact is not None:  # the contact alone: the belt's loads' share
        variants["contact alone"] = replace(v, track_system=replace(v.track_system, belt=None),
                                            hull_mass_kg=v.riding_mass_kg, pitch_inertia_kgm2=v.riding_pitch_inertia_kgm2,
                                            roll_inertia_kgm2=v.riding_roll_inertia_kgm2)
    print(f"{vehicle} ({v.n_stations} stations), geometry {geometry}, {duration_s:g} s simulated, step 5e-4 s")
    for name, veh in variants.items():
        contact = "unilateral"
        t0, c0 = time.perf_counter(), time.process_time()
        r = tr.simulate(veh, "rms-course-2in", terrain_right="rms-course-4in", speed_kmh=20.0, duration_s=duration_s,
                        start_m=100.0, model="multibody", geometry=geometry, contact=contact)
        t1, c1 = time.perf_counter(), time.process_time()
        print(f"  {name:22s} {(t1 - t0) / duration_s:6.2f} s wall, {(c1 - c0) / duration_s:6.2f} s CPU per simulated "
              f"second (placement and statics included); RMS driver acc "
              f"{np.sqrt(np.mean(r['driver_acceleration_mps2'] ** 2)):.4f} m/s^2")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "budget":
        budget(sys.argv[2], *(float(a) for a in sys.argv[3:5]))
    elif len(sys.argv) > 1 and sys.argv[1] == "track":
        track(sys.argv[2], *(float(a) for a in sys.argv[3:4]), *sys.argv[4:5])
    else:
        main(float(sys.argv[1]) if len(sys.argv) > 1 else 2.0)
