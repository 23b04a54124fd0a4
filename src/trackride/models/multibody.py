"""An independent multibody model of the station in Exudyn (paper Sect. 6, Fig. 5).

Nothing here uses the state-space equations: the mechanism is assembled from bodies and
joints, and Exudyn's implicit generalized-alpha solver integrates the constrained
equations (index-3 DAE) it builds from them. The same station builder,
:func:`add_station`, puts a station on the hull of this single-station model (hull on a
vertical slider) and on the free hull of the full vehicle
(:mod:`trackride.models.multibody_vehicle`).

Frame (3-D, ISO 8855): x forward, y left, z up; gravity -g in z on every body. A station
lies in the hull's x-z plane at its own y; its arm turns about the hull's y axis.

* hull: rigid body (Euler-parameter node); here its x, y and rotations are held exactly
  by a generic joint to ground (a vertical prismatic joint);
* arm + wheel: rigid body of mass m_l, its node at the wheel centre; by default all of
  m_l sits there with no rotational inertia (the paper's lumping); with
  ``arm_mass_fraction`` = a, the share a of m_l is a uniform arm from O to the wheel
  centre (to measure what the lumping costs). Revolute joint to the hull at O (axis y);
  the wheel centre sits L cos(alpha_l + phi) below O and L sin(alpha_l + phi) behind it;
* connecting rod: a massless rigid link of length L_p, a distance constraint between the
  crank point on the arm and the piston (a rod body with two revolute joints would close
  the planar loop with redundant constraints in 3-D);
* piston: rigid body of small mass m_p on a prismatic joint along the cylinder axis,
  fixed in the hull;
* strut: a spring-damper connector along the cylinder axis between the piston and a
  point of the hull on the axis; its force law is the polytropic gas force P(x) A
  (Eqs. 4-5, x measured by the connector's own length) plus the damper c x', an Exudyn
  *symbolic* user function (an expression tree evaluated in C++, no Python per call);
* track: a coordinate spring on the wheel centre's vertical coordinate: k_t times the
  compression ``z_free + Y(t) - z_wheel`` with z_free the wheel-centre height at which
  the track is unloaded on flat ground. Bilateral: Exudyn's built-in linear law;
  unilateral: a symbolic user function that never pulls. Y(t) enters through the
  connector's offset, set once per step (at the step's end time) by a pre-step function;
* stops: a torsional spring-damper between hull and arm about the pivot axis with the
  elastic stop law of the other models (symbolic user function).

Placement of the slider-crank of Eq. (1) in the hull (docs/model.md, the slider-crank): the
cylinder frame (a along compression, b normal) is rotated by alpha_l + beta + gamma from
the hull's rearward axis in the station plane, which puts the crank point on the arm
line at radius L_c from O. The paper does not give this orientation; the station's
dynamics do not depend on it (only the weight of the small piston mass does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import GasVolumeExhaustedError, KinematicsError, ParameterError, SolverError
from ..physics.gas_spring import gas_pressure_of
from ..physics.kinematics import rod_offset_of as rod_offset
from ..physics.kinematics import strut_compression_of as strut_compression
from ..physics.kinematics import strut_lever_of as strut_lever
from ..physics.laws import ElasticStops, LossyContact, track_law
from ..statics import equilibrium

__all__ = [
    "MultibodyModel",
    "StationPlacement",
    "StationHandles",
    "HullRef",
    "add_station",
    "add_hull",
    "DEFAULT_STEP_S",
    "DEFAULT_LINK_MASS_KG",
    "exudyn_available",
]

#: Default time step [s]; the convergence test shows its error is far below model differences.
DEFAULT_STEP_S = 5e-4
#: Default mass of the piston [kg] (see the error budget); the rod is a massless link.
DEFAULT_LINK_MASS_KG = 1e-4
#: Distance along the cylinder axis from the piston at full rebound to the strut's hull point [m].
_STRUT_REFERENCE_M = 1.0
#: Compression at which the gas law is capped, as a share of the gas column V_o / A.
_VOLUME_CAP = 1.0 - 1e-9
#: Radius of gyration of the piston [m] (its rotations are held by the prismatic joint).
_PISTON_GYRATION_M = 0.05


def exudyn_available() -> bool:
    try:
        import exudyn  # noqa: F401
    except ImportError:
        return False
    return True


def check_positive(**values):
    """Raise ParameterError unless every keyword value is a number > 0."""
    for key, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise ParameterError(f"{key} = {value!r}: must be a number > 0")


# ---- geometry of one station in its own plane ------------------------------------------------


def cylinder_frame(station):
    """Cylinder axis e_a (along compression) and normal e_b in the station plane, (rearward, up)."""
    s = station
    theta_r = s.arm_angle_rebound_rad + s.crank_angle_beta_rad + s.crank_angle_gamma_rad
    return np.array([math.cos(theta_r), math.sin(theta_r)]), np.array([-math.sin(theta_r), math.cos(theta_r)])


def station_geometry(station, phi):
    """Points [m] of the mechanism at arm rotation ``phi`` [rad], in the station plane from O.

    Coordinates (rearward, up): wheel centre W, crank point C, piston P (Eq. 1's slider-crank).
    """
    s = station
    e_a, e_b = cylinder_frame(s)
    th0 = s.crank_angle_beta_rad + s.crank_angle_gamma_rad
    th = th0 - phi
    a_c, b_c = -s.crank_radius_m * math.sin(th), -s.crank_radius_m * math.cos(th)
    b_p = -s.crank_radius_m * math.cos(th0) - s.rod_length_m * math.sin(s.rod_angle_delta_rad)
    h = float(rod_offset(phi, s))
    a_p = a_c + math.sqrt(s.rod_length_m**2 - h**2)
    ang = s.arm_angle_rebound_rad + phi
    return {
        "W": s.arm_length_m * np.array([math.sin(ang), -math.cos(ang)]),
        "C": a_c * e_a + b_c * e_b,
        "P": a_p * e_a + b_p * e_b,
    }


def plane_to_hull(point):
    """A station-plane vector (rearward, up) as a hull-frame 3-vector (x forward, y left, z up)."""
    return np.array([-point[0], 0.0, point[1]])


def rotation_angle_y(R):
    """Angle [rad] of a rotation about y from its matrix (positive: right-hand about +y)."""
    return np.arctan2(R[..., 0, 2], R[..., 0, 0])


# ---- the Exudyn items --------------------------------------------------------------------------


@dataclass(frozen=True)
class HullRef:
    """The hull as a station builder needs it: its body, node and reference position [m] (unrotated)."""

    body: object
    node: object
    position_m: np.ndarray


@dataclass(frozen=True)
class StationPlacement:
    """Where a station is built.

    pivot_m: global position of the pivot O at build time (hull unrotated) [m];
    phi_rad: arm rotation from full rebound at which the bodies are built [rad] (the
    static solve starts there); track_free_z_m: height of the wheel centre at which the
    track is unloaded on flat ground (Y = 0) [m].
    """

    pivot_m: tuple
    phi_rad: float
    track_free_z_m: float


@dataclass
class StationHandles:
    """The Exudyn items of one station and what post-processing needs to read them."""

    station: object
    placement: StationPlacement
    arm_node: object
    piston_node: object
    track: object
    track_offset_m: float  # track offset at Y = 0: z_free - z_wheel at build [m]
    axis: np.ndarray  # cylinder axis (compression) in the hull frame
    piston_rel_m: np.ndarray  # piston minus hull node at build [m]
    wheel_m: np.ndarray  # wheel centre at build [m]
    x_ref_m: float  # strut compression at build [m]
    keep: list = field(default_factory=list)  # symbolic user functions must outlive the system
    arm_body: object = None  # the arm + wheel body (for loads on it)
    ground_rate: list = field(default_factory=lambda: [0.0])  # dY/dt [m/s] under the wheel (set_track_input)


def add_hull(mbs, mass_kg, inertia_kgm2, position_m, gravity_mps2, held_axes):
    """Add the hull: a rigid body of ``mass_kg`` with principal inertias ``inertia_kgm2`` (Ixx, Iyy, Izz)
    about its CG at ``position_m``, gravity on it, and a generic joint to ground holding the
    ``held_axes`` (x, y, z, rot x, rot y, rot z; 1 = held exactly)."""
    import exudyn as exu
    from exudyn.utilities import RigidBodyInertia

    inertia = RigidBodyInertia(mass=mass_kg, inertiaTensor=np.diag(inertia_kgm2))
    body = mbs.CreateRigidBody(referencePosition=list(position_m), inertia=inertia, gravity=[0.0, 0.0, -gravity_mps2],
                               nodeType=exu.NodeType.RotationEulerParameters, show=False)
    ground = mbs.CreateGround(referencePosition=[0.0, 0.0, 0.0], show=False)
    mbs.CreateGenericJoint(itemNumbers=[ground, body], position=list(position_m), constrainedAxes=list(held_axes), show=False)
    return HullRef(body=body, node=mbs.GetObject(body)["nodeNumber"], position_m=np.asarray(position_m, dtype=float))


def _arm_inertia(station, arm_mass_fraction, arm_dir):
    """Mass, centre of mass (from the wheel centre) and inertia tensor at the COM of arm + wheel."""
    L, m, a = station.arm_length_m, station.unsprung_mass_kg, arm_mass_fraction
    d_com = a * L / 2.0  # the uniform arm's share pulls the COM from the wheel towards O
    com = -d_com * arm_dir
    u = arm_dir.reshape(3, 1)
    perp = np.eye(3) - u @ u.T
    wheel = (1.0 - a) * m * d_com**2 * perp  # point mass at the wheel, d_com from the COM
    rod = a * m * (L**2 / 12.0 + (L / 2.0 - d_com) ** 2) * perp  # uniform arm about the common COM
    return m, com, wheel + rod


def add_station(mbs, hull, station, placement, *, contact="bilateral", stops=True, link_mass_kg=DEFAULT_LINK_MASS_KG,
                arm_mass_fraction=0.0):
    """Build one station's bodies, joints and force laws on ``hull`` (a :class:`HullRef`).

    ``placement`` (:class:`StationPlacement`) gives the pivot, the build angle and the
    track's free height. Returns the :class:`StationHandles`; the track's ground input is
    set with :func:`set_track_input`.
    """
    import exudyn as exu
    from exudyn.advancedUtilities import CreateSymbolicUserFunction
    from exudyn.itemInterface import ObjectConnectorSpringDamper
    from exudyn.utilities import MarkerBodyPosition, RigidBodyInertia

    esym = exu.symbolic
    s = station
    g = s.gravity_mps2
    O = np.asarray(placement.pivot_m, dtype=float)
    W = O + plane_to_hull(wheel_position(s, placement.phi_rad))
    arm_dir = (W - O) / s.arm_length_m
    keep = []
    ground_rate = [0.0]
    # arm + wheel: node at the wheel centre, body frame = global frame at build
    mass, com, inertia = _arm_inertia(s, arm_mass_fraction, arm_dir)
    arm_inertia = RigidBodyInertia(mass=mass, inertiaTensor=inertia, com=com, inertiaTensorAtCOM=True)
    arm = mbs.CreateRigidBody(referencePosition=list(W), inertia=arm_inertia,
                              gravity=[0.0, 0.0, -g], nodeType=exu.NodeType.RotationEulerParameters, show=False)
    mbs.CreateRevoluteJoint(itemNumbers=[hull.body, arm], position=list(O), axis=[0.0, 1.0, 0.0], show=False)
    if s.type == "torsion-bar":  # the bar (and the stops) on the joint, the telescopic damper between two points
        from .multibody_torsion import add_torsion_parts

        add_torsion_parts(mbs, hull, arm, s, O, W, placement, stops, keep)
        track = _add_track(mbs, arm, s, placement, W, contact, keep, ground_rate)
        return StationHandles(station=s, placement=placement, arm_node=mbs.GetObject(arm)["nodeNumber"],
                              piston_node=None, track=track, track_offset_m=float(placement.track_free_z_m - W[2]),
                              axis=None, piston_rel_m=None, wheel_m=W,
                              x_ref_m=float(s.damper_mount.geometry(placement.phi_rad)[0]), keep=keep, arm_body=arm,
                              ground_rate=ground_rate)
    geo = station_geometry(s, placement.phi_rad)
    geo0 = station_geometry(s, 0.0)
    e_a2, _ = cylinder_frame(s)
    axis = plane_to_hull(e_a2)
    C, P = (O + plane_to_hull(geo[k]) for k in ("C", "P"))
    # piston on the cylinder axis: prismatic joint in the hull
    r2 = _PISTON_GYRATION_M**2
    piston_inertia = RigidBodyInertia(mass=link_mass_kg, inertiaTensor=np.eye(3) * link_mass_kg * r2)
    piston = mbs.CreateRigidBody(referencePosition=list(P), inertia=piston_inertia,
                                 gravity=[0.0, 0.0, -g], nodeType=exu.NodeType.RotationEulerParameters, show=False)
    mbs.CreatePrismaticJoint(itemNumbers=[hull.body, piston], position=list(P), axis=list(axis), show=False)
    # connecting rod: a massless link of length L_p from the crank point to the piston
    mbs.CreateDistanceConstraint(itemNumbers=[arm, piston], localPosition0=list(C - W), localPosition1=[0.0, 0.0, 0.0],
                                 distance=s.rod_length_m, show=False)
    # strut: gas + damper along the axis, between the piston and a hull point on the axis
    head = O + plane_to_hull(geo0["P"]) + _STRUT_REFERENCE_M * axis
    m_head = mbs.AddMarker(MarkerBodyPosition(bodyNumber=hull.body, localPosition=list(head - hull.position_m)))
    m_pis = mbs.AddMarker(MarkerBodyPosition(bodyNumber=piston, localPosition=[0.0, 0.0, 0.0]))
    p_reb, v0, area, n, c = s.charging_pressure_pa, s.gas_volume_m3, s.piston_area_m2, s.polytropic_index, s.damping_ns_per_m
    x_cap = _VOLUME_CAP * v0 / area

    def strut_force(mbs_, t, itemNumber, deltaL, deltaL_t, stiffness, damping, force):
        # compression x = shortening of the piston-to-head distance; returns the tension (Eq. 4-5 + c x')
        x = esym.min(-deltaL, x_cap)
        return -(p_reb * esym.pow(v0 / (v0 - area * x), n) * area - c * deltaL_t)

    strut = mbs.AddObject(ObjectConnectorSpringDamper(markerNumbers=[m_head, m_pis], referenceLength=_STRUT_REFERENCE_M))
    keep.append(CreateSymbolicUserFunction(mbs, strut_force, "springForceUserFunction", strut))
    mbs.SetObjectParameter(strut, "springForceUserFunction", keep[-1])
    track = _add_track(mbs, arm, s, placement, W, contact, keep, ground_rate)
    offset = float(placement.track_free_z_m - W[2])
    if stops:
        k_stop, phi_ref, phi_bump = s.stop_stiffness, placement.phi_rad, s.bump_stop_angle_rad

        def stop_moment(mbs_, t, itemNumber, rotation, angularVelocity, stiffness, damping, offset):
            phi = phi_ref + rotation  # the elastic stops of the other models, as a restoring moment
            return k_stop * (esym.min(phi, 0.0) + esym.max(phi - phi_bump, 0.0))

        spring = mbs.CreateTorsionalSpringDamper(itemNumbers=[hull.body, arm], position=list(O), axis=[0.0, 1.0, 0.0], show=False)
        keep.append(CreateSymbolicUserFunction(mbs, stop_moment, "springTorqueUserFunction", spring))
        mbs.SetObjectParameter(spring, "springTorqueUserFunction", keep[-1])
    return StationHandles(station=s, placement=placement, arm_node=mbs.GetObject(arm)["nodeNumber"],
                          piston_node=mbs.GetObject(piston)["nodeNumber"], track=track, track_offset_m=offset, axis=axis,
                          piston_rel_m=P - hull.position_m, wheel_m=W, x_ref_m=float(strut_compression(placement.phi_rad, s)),
                          keep=keep, arm_body=arm, ground_rate=ground_rate)


def wheel_position(station, phi):
    """The wheel centre at arm rotation ``phi`` [rad] in the station plane from O (rearward, up) [m]."""
    ang = station.arm_angle_rebound_rad + phi
    return station.arm_length_m * np.array([math.sin(ang), -math.cos(ang)])


def _add_track(mbs, arm, s, placement, W, contact, keep, ground_rate):
    """The track: a spring on the wheel centre's vertical coordinate, force k_t (offset - u_z) with offset
    z_free - z_W + Y (bilateral: Exudyn's linear law; unilateral: a symbolic law that never pulls), or the track
    system's lossy contact (a :class:`~trackride.physics.laws.LossyContact`): a Python law that calls the lumped
    models' own kernel (:meth:`~trackride.physics.laws.LossyContact.force`) at the compression offset - u_z and its rate
    dY/dt - u_z'. The ground's rate is not a coordinate Exudyn sees (the ground node stands still; Y moves the
    offset, a parameter): it is ``ground_rate[0]`` [m/s], set with Y by :func:`set_track_input`."""
    import exudyn as exu
    from exudyn.advancedUtilities import CreateSymbolicUserFunction
    from exudyn.itemInterface import MarkerNodeCoordinate, NodePointGround, ObjectConnectorCoordinateSpringDamper

    esym = exu.symbolic
    n_ground = mbs.AddNode(NodePointGround())
    m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
    m_wheel_z = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.GetObject(arm)["nodeNumber"], coordinate=2))
    offset = float(placement.track_free_z_m - W[2])
    if isinstance(contact, LossyContact):
        k, c = contact.stiffness_n_per_m, contact.damping_ns_per_m
        # the parameters Exudyn reads for its Jacobian of the connector; the force is the user function's
        track = mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_ground, m_wheel_z], stiffness=k,
                                                                    damping=c, offset=offset))

        def lossy(mbs_, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            # the connector's force pulls the wheel down when positive: minus the contact's push
            return -contact.force(offset - displacement, ground_rate[0] - velocity)

        keep.append(lossy)
        mbs.SetObjectParameter(track, "springForceUserFunction", lossy)
        return track
    track = mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_ground, m_wheel_z],
                                                                stiffness=s.track_stiffness_n_per_m, offset=offset))
    if contact == "unilateral":
        def never_pulls(mbs_, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            return esym.min(stiffness * (displacement - offset), 0.0)

        keep.append(CreateSymbolicUserFunction(mbs, never_pulls, "springForceUserFunction", track))
        mbs.SetObjectParameter(track, "springForceUserFunction", keep[-1])
    elif contact != "bilateral":
        raise ParameterError(f"contact = {contact!r}: allowed values are bilateral, unilateral")
    return track


def set_track_input(mbs, handles, y_m, rates_mps=None):
    """Set the ground input Y [m] under each station (the tracks' offsets), one value per handle, and its rate
    dY/dt [m/s] (``rates_mps``; None: the ground at rest), which only a lossy contact's damper reads."""
    y_m = np.asarray(y_m, dtype=float)
    if y_m.shape != (len(handles),):
        raise ParameterError(f"ground inputs of shape {y_m.shape}: allowed ({len(handles)},), one per station")
    rates = np.zeros(len(handles)) if rates_mps is None else np.asarray(rates_mps, dtype=float)
    if rates.shape != (len(handles),):
        raise ParameterError(f"ground rates of shape {rates.shape}: allowed ({len(handles)},), one per station")
    for h, y, r in zip(handles, y_m, rates):
        mbs.SetObjectParameter(h.track, "offset", h.track_offset_m + float(y))
        h.ground_rate[0] = float(r)


# ---- solving and reading -----------------------------------------------------------------------

_BODY_OUTPUTS = ("Position", "Velocity", "Acceleration", "RotationMatrix", "AngularVelocity", "AngularAcceleration")


def add_sensors(mbs, node, outputs=_BODY_OUTPUTS):
    """Internal-storage sensors on ``node`` for each output variable name in ``outputs``."""
    import exudyn as exu
    from exudyn.itemInterface import SensorNode

    return {name: mbs.AddSensor(SensorNode(nodeNumber=node, storeInternal=True, writeToFile=False,
                                           outputVariableType=getattr(exu.OutputVariableType, name))) for name in outputs}


def station_sensors(mbs, handles):
    """The sensors post-processing of a station reads: arm (wheel centre) kinematics, piston position."""
    out = {"arm": add_sensors(mbs, handles.arm_node)}
    if handles.piston_node is not None:  # a torsion-bar station has no piston
        out["piston"] = add_sensors(mbs, handles.piston_node, ("Position",))
    return out


def solver_settings(duration_s, sample_hz, step_s, spectral_radius, newton_tolerance, sparse=False):
    """Exudyn settings: fixed-step generalized-alpha, full Newton, internal sensors at ``sample_hz``."""
    import exudyn as exu

    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = duration_s
    ss.timeIntegration.numberOfSteps = int(round(duration_s / step_s))
    ss.timeIntegration.generalizedAlpha.spectralRadius = spectral_radius
    ss.timeIntegration.newton.relativeTolerance = newton_tolerance
    ss.timeIntegration.newton.absoluteTolerance = newton_tolerance
    ss.timeIntegration.newton.useModifiedNewton = False
    ss.timeIntegration.verboseMode = 0
    ss.timeIntegration.adaptiveStep = False
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = 1.0 / sample_hz
    ss.solution.sensors.active = True
    ss.show.computationTime = False
    ss.show.statistics = False
    ss.staticSolver.newton.relativeTolerance = 1e-13
    ss.staticSolver.newton.absoluteTolerance = 1e-10
    ss.staticSolver.verboseMode = 0
    ss.staticSolver.numberOfLoadSteps = 1
    # Newton converges only linearly on a hull free to pitch (contraction about 0.45 per iteration on a
    # 2 x 2 vehicle with unequal loads: the Jacobian Exudyn assembles is not the exact one), so it gets
    # the iterations it needs to reach the tolerance
    ss.staticSolver.newton.maxIterations = 200
    if sparse:
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return ss


#: Relative residual (of Newton's initial one) at which a static solve that failed at the settings' is accepted.
STATIC_FALLBACK_RELATIVE_TOLERANCE = 1e-7


def _static_newton(mbs, ss):
    """One Exudyn static solve from the initial configuration: True where Newton met the tolerances."""
    import exudyn as exu

    printing = exu.config.printToConsole
    exu.config.printToConsole = False  # its failure banner: the caller says what failed, and where
    try:
        return bool(mbs.SolveStatic(ss))
    except Exception:  # Exudyn raises its own SolverError when Newton fails
        return False
    finally:
        exu.config.printToConsole = printing


def solve_static(mbs, ss, what, at_rest_already=False):
    """Exudyn's static solve from the built configuration; it becomes the initial state of the run. Returns the
    relative residual Newton met: the settings' own, or STATIC_FALLBACK_RELATIVE_TOLERANCE where it failed at those.

    ``at_rest_already``: the initial configuration is a solved rest of the same equations (a start copied from
    another solve); if Newton fails from it, it is kept (relative residual 0.0 of that rest)."""
    import exudyn as exu

    tight = ss.staticSolver.newton.relativeTolerance
    if _static_newton(mbs, ss):
        met = tight
    elif at_rest_already:  # the initial configuration stays the rest the run starts from
        return 0.0
    else:  # Exudyn's Newton can reach ~1e-8 of its initial residual in one step and then drift away from the
        # rest at a linear rate above 1 (the tall MBT and IFV presets as built: 6e-9 and 6e-8 after one step, then
        # x1.14 and x8.8 an iteration, with the Jacobian differentiated numerically as well, while the rest it
        # leaves is stable: 2 s on level ground from it stay within 1e-8 m/s^2); from the built pose again it stops
        # at STATIC_FALLBACK_RELATIVE_TOLERANCE (docs/vehicle.md, "The vehicle as built")
        met = max(tight, STATIC_FALLBACK_RELATIVE_TOLERANCE)
        ss.staticSolver.newton.relativeTolerance = met
        try:
            if not _static_newton(mbs, ss):
                raise SolverError(f"t = 0 s: Exudyn's static solver found no equilibrium of the {what}", time_s=0.0)
        finally:
            ss.staticSolver.newton.relativeTolerance = tight
    q = mbs.systemData.GetODE2Coordinates()
    mbs.systemData.SetODE2Coordinates(q, configuration=exu.ConfigurationType.Initial)
    return met


def sensor_samples(mbs, sensors, duration_s, sample_hz):
    """Stored sensor data at the sample times: (t, {key: array}), rows picked at the steps nearest each sample.

    ``sensors`` is a nested dict of sensor numbers; the result has the same nesting.
    """
    flat = {}

    def walk(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, prefix + (k,))
            else:
                flat[prefix + (k,)] = mbs.GetSensorStoredData(v)

    walk(sensors, ())
    n_stored = min(len(v) for v in flat.values())
    t = next(iter(flat.values()))[:n_stored, 0]
    n_out = int(math.floor(duration_s * sample_hz + 1e-9)) + 1
    t_target = np.arange(n_out) / sample_hz
    t_target = t_target[t_target <= (float(t[-1]) if len(t) else -1.0) + 1e-12]
    idx = np.clip(np.searchsorted(t, t_target - 1e-9), 0, max(n_stored - 1, 0))
    out = {}
    for key, v in flat.items():
        rows = v[idx, 1:] if n_stored else np.zeros((0, v.shape[1] - 1))
        if key[-1] == "RotationMatrix":
            rows = rows.reshape(-1, 3, 3)
        d = out
        for k in key[:-1]:
            d = d.setdefault(k, {})
        d[key[-1]] = rows
    return t_target, out


def station_kinematics(h, arm, piston, hull):
    """Per-sample arm rotation from full rebound [rad], its rate and acceleration (relative to the hull),
    strut compression along the cylinder axis [m] and wheel-centre height [m], from sensor arrays."""
    R_h = hull["RotationMatrix"]
    rel = np.einsum("nji,njk->nik", R_h, arm["RotationMatrix"])  # R_h^T R_arm
    phi = h.placement.phi_rad + rotation_angle_y(rel)
    e_y = R_h[:, :, 1]
    rate = np.einsum("ni,ni->n", e_y, arm["AngularVelocity"] - hull["AngularVelocity"])
    acc = np.einsum("ni,ni->n", e_y, arm["AngularAcceleration"] - hull["AngularAcceleration"])
    if piston is None:  # a torsion-bar station: its damper's compression from the arm's rotation
        x = np.array([h.station.damper_mount.geometry(p)[0] for p in phi])
        return phi, rate, acc, x, arm["Position"][:, 2]
    rel_p = np.einsum("nji,nj->ni", R_h, piston["Position"] - hull["Position"])  # hull frame
    x = h.x_ref_m + (rel_p - h.piston_rel_m) @ h.axis
    return phi, rate, acc, x, arm["Position"][:, 2]


def run_dynamic(mbs, ss, pre_step):
    """Integrate with generalized-alpha, ``pre_step(mbs, t)`` setting the inputs at each step's end time t;
    returns whether the run completed."""
    import exudyn as exu
    import exudyn.solver

    raised = []

    def guarded(mbs_, t):
        try:
            pre_step(mbs_, t)
        except Exception as exc:  # an input that fails (e.g. a terrain too short) stops the run and is raised as it is
            raised.append(exc)
            return False
        return True

    mbs.SetPreStepUserFunction(guarded)
    # Python load functions (the vehicle's lever torques) allocate at every residual by design; Exudyn's check for
    # that prints a performance warning into every run, so its threshold is lifted (it changes nothing in the solve)
    exudyn.solver.solverCheckMemoryAllocationsThreshold = math.inf
    try:
        ok = bool(mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha))
    except Exception:  # Exudyn raises its own SolverError when Newton fails for good
        ok = False
    if raised:
        raise raised[0]
    return ok


def strut_signals(station, phi, rate, x):
    """The strut columns of a multibody run from the arm's rotation ``phi`` [rad] and rate [rad/s] and the measured
    compression ``x`` [m]: (compression rate [m/s], gas pressure [Pa], gas force [N], damper force [N], strut force
    [N]). On a torsion-bar station they are its controlled damper's (telescopic, or rotary at the wheel), with no gas."""
    s = station
    law = s.damper_law()
    if s.type == "hydro-gas":
        x_rate = strut_lever(phi, s) * rate
        pressure = gas_pressure_of(x, s)
        gas = pressure * s.piston_area_m2
        along = gas
    else:
        x_rate = np.array([s.damper_mount.geometry(p)[1] for p in np.atleast_1d(phi)]).reshape(np.shape(phi)) * rate
        pressure = gas = np.full(np.shape(phi), np.nan)
        along = 0.0
    damping = law(x, x_rate)
    return x_rate, pressure, gas, damping, along + damping


def station_failure(t, phi, x, station, what):
    """The first physical failure of a station in a run: (index, error) or None.

    Past the slider-crank's dead point (the lumped models stop there too) or the gas
    volume exhausted (the gas law is capped just short of it); a torsion-bar station has neither.
    """
    if station.type != "hydro-gas":
        return None
    past = ~(strut_lever(phi, station) > 0.0)
    empty = x >= (1.0 - 1e-6) * station.gas_volume_m3 / station.piston_area_m2
    found = []
    if past.any():
        i = int(np.argmax(past))
        found.append((i, KinematicsError(
            f"t = {t[i]:.6g} s: {what}the arm reached {math.degrees(phi[i]):.2f} deg from full rebound, past the "
            "dead point of the slider-crank of Eq. (1) (f1 <= 0 or not assembled): arm past its stops",
            time_s=float(t[i]))))
    if empty.any():
        i = int(np.argmax(empty))
        found.append((i, GasVolumeExhaustedError(
            f"t = {t[i]:.6g} s: multibody run failed: {what}the strut compression exhausts the gas volume", time_s=float(t[i]))))
    return min(found, key=lambda f: f[0]) if found else None


def solver_failure(t, step_s):
    """The typed error of a run Exudyn's Newton gave up on, at the last stored sample."""
    t_fail = float(t[-1]) if len(t) else 0.0
    return SolverError(f"t = {t_fail:.6g} s: multibody run failed: Exudyn's generalized-alpha solver did not converge "
                       f"(step_s = {step_s:g})", time_s=t_fail)


# ---- the single-station model --------------------------------------------------------------------


class MultibodyModel:
    """The Exudyn model of one station; :meth:`run` integrates it over a base input.

    Parameters
    ----------
    station : Station
    contact, stops : as for the other models
    link_mass_kg : mass of the piston [kg] (the connecting rod is a massless link)
    arm_mass_fraction : share of m_l in a uniform arm from O to the wheel (0: lumped)
    step_s : generalized-alpha time step [s]
    spectral_radius : generalized-alpha spectral radius at infinity (numerical damping of
        high frequencies; 1 = none)
    """

    name = "multibody"
    lever_mode = "mechanism"
    gravity = True

    def __init__(self, station, *, contact="bilateral", stops=True, link_mass_kg=DEFAULT_LINK_MASS_KG,
                 step_s=DEFAULT_STEP_S, spectral_radius=0.9, newton_tolerance=1e-10, arm_mass_fraction=0.0):
        if not exudyn_available():
            raise ParameterError("model = 'multibody': needs the exudyn package (pip install 'trackride[multibody]')")
        check_positive(link_mass_kg=link_mass_kg, step_s=step_s)
        if isinstance(arm_mass_fraction, bool) or not isinstance(arm_mass_fraction, (int, float)) \
                or not 0.0 <= arm_mass_fraction < 1.0:
            raise ParameterError(f"arm_mass_fraction = {arm_mass_fraction!r}: allowed 0 <= a < 1")
        if not 0.0 <= spectral_radius <= 1.0:
            raise ParameterError(f"spectral_radius = {spectral_radius!r}: allowed 0 to 1")
        s = station
        self.station = s
        self.contact = contact
        self.stops = stops
        self.track = track_law(contact, s.track_stiffness_n_per_m)
        self.stop = ElasticStops(s.stop_stiffness, 0.0, s.bump_stop_angle_rad)  # about full rebound
        self.damper = s.damper_law()
        self.link_mass = float(link_mass_kg)
        self.arm_mass_fraction = float(arm_mass_fraction)
        self.step_s = float(step_s)
        self.spectral_radius = float(spectral_radius)
        self.newton_tolerance = float(newton_tolerance)
        # start from the mechanism's own equilibrium (its strut moment is F f1)
        self.eq = equilibrium(s, "mechanism")
        self.phi_st = self.eq.phi_st_rad
        self.rho = self.eq.rho_l_rad
        self.static_phi_rad = None  # set by the static solve in run()

    def _build(self):
        import exudyn as exu

        s = self.station
        sc = exu.SystemContainer()
        mbs = sc.AddSystem()
        # hull on a vertical slider, its node at the pivot O (the origin)
        hull = add_hull(mbs, s.sprung_mass_kg, (1.0, 1.0, 1.0), np.zeros(3), s.gravity_mps2, (1, 1, 0, 1, 1, 1))
        W = plane_to_hull(wheel_position(s, self.phi_st))
        preload = (s.sprung_mass_kg + s.unsprung_mass_kg + self.link_mass) * s.gravity_mps2 / s.track_stiffness_n_per_m
        placement = StationPlacement(pivot_m=(0.0, 0.0, 0.0), phi_rad=self.phi_st, track_free_z_m=float(W[2] + preload))
        handles = add_station(mbs, hull, s, placement, contact=self.contact, stops=self.stops, link_mass_kg=self.link_mass,
                              arm_mass_fraction=self.arm_mass_fraction)
        return sc, mbs, hull, handles

    def run(self, y_of_t, duration_s, sample_hz=1000.0):
        """Integrate over the base input ``y_of_t(t)`` [m]; return (t, Z, extras, failure) at ``sample_hz``.

        Z = [dphi_l/dt, dX/dt, phi_l, X] about the model's own (solved) static equilibrium;
        extras hold the hull and arm accelerations from the solver, the strut compression
        measured along the cylinder axis and the wheel rise. ``failure`` is None, or the
        typed error of a failed run (the samples then stop where it failed).
        """
        sc, mbs, hull, h = self._build()
        sensors = {"hull": add_sensors(mbs, hull.node), **station_sensors(mbs, h)}
        mbs.Assemble()
        ss = solver_settings(duration_s, sample_hz, self.step_s, self.spectral_radius, self.newton_tolerance)
        solve_static(mbs, ss, "multibody station")  # Newton from the analytic mechanism equilibrium, Y = 0
        static = _static_state(mbs, hull, h)
        self.static_phi_rad = static["phi"]
        ok = run_dynamic(mbs, ss, lambda mbs_, t: set_track_input(mbs_, [h], [y_of_t(t)]))
        t, data = sensor_samples(mbs, sensors, duration_s, sample_hz)
        failure = None if ok else solver_failure(t, self.step_s)
        phi, rate, acc, x, z_w = station_kinematics(h, data["arm"], data.get("piston"), data["hull"])
        found = station_failure(t, phi, x, self.station, "")
        if found is not None and (failure is None or t[found[0]] <= failure.time_s):
            failure, n = found[1], found[0]
            t, phi, rate, acc, x, z_w = t[:n], phi[:n], rate[:n], acc[:n], x[:n], z_w[:n]
            data = {"hull": {k: v[:n] for k, v in data["hull"].items()}}
        hull_z = data["hull"]["Position"][:, 2]
        Z = np.column_stack([rate, data["hull"]["Velocity"][:, 2], phi - static["phi"], hull_z - static["hull_z"]])
        extras = {
            "bounce_acceleration_mps2": data["hull"]["Acceleration"][:, 2],
            "arm_acceleration_radps2": acc,
            "strut_compression_m": x,
            "wheel_rise_m": z_w - static["wheel_z"],
            "preload_m": static["compression"],
        }
        return t, Z, extras, failure

    # ---- signals in the common layout -------------------------------------------------------

    def signals(self, t, Z, Y, extras):
        """Labelled time series in the layout of the other models (from the multibody run's own outputs)."""
        s = self.station
        u1, phi_l = Z[:, 0], Z[:, 2]
        phi = self.static_phi_rad + phi_l
        rise = extras["wheel_rise_m"]
        stop_moment = self.stop(phi) if self.stops else 0.0 * phi
        x = extras["strut_compression_m"]
        x_rate, pressure, gas, damping, strut = strut_signals(s, phi, u1, x)
        return {
            "time_s": t, "terrain_m": Y, "bounce_m": Z[:, 3], "bounce_velocity_mps": Z[:, 1],
            "bounce_acceleration_mps2": extras["bounce_acceleration_mps2"], "arm_angle_rad": Z[:, 2],
            "arm_rate_radps": Z[:, 0], "arm_acceleration_radps2": extras["arm_acceleration_radps2"],
            "arm_angle_from_rebound_rad": phi, "wheel_rise_m": rise, "strut_compression_m": x,
            "strut_velocity_mps": x_rate, "gas_pressure_pa": pressure, "gas_force_n": gas, "damper_force_n": damping,
            "strut_force_n": strut, "track_force_n": self.track(extras["preload_m"] - (rise - Y)),
            "stop_moment_nm": stop_moment,
        }


def static_output(mbs, node, var):
    """Output ``var`` (an OutputVariableType name) of ``node`` in the solved static configuration
    (rotation matrices as 3 x 3)."""
    import exudyn as exu

    value = np.asarray(mbs.GetNodeOutput(node, getattr(exu.OutputVariableType, var), configuration=exu.ConfigurationType.Initial))
    return value.reshape(3, 3) if var == "RotationMatrix" else value


def static_station(mbs, hull, h):
    """Static arm rotation from full rebound [rad], wheel centre [m] and track compression [m] of a station."""
    R_h, R_a = static_output(mbs, hull.node, "RotationMatrix"), static_output(mbs, h.arm_node, "RotationMatrix")
    wheel = static_output(mbs, h.arm_node, "Position")
    return float(h.placement.phi_rad + rotation_angle_y(R_h.T @ R_a)), wheel, float(h.placement.track_free_z_m - wheel[2])


def _static_state(mbs, hull, h):
    """Static values of a station on its slider hull, read from the solved configuration."""
    phi, wheel, compression = static_station(mbs, hull, h)
    return {"phi": phi, "hull_z": float(static_output(mbs, hull.node, "Position")[2]), "wheel_z": float(wheel[2]),
            "compression": compression}
