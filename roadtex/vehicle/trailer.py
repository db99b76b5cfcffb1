"""The single-axle test trailer in pybullet, towed by a hitch at constant speed.

Bodies and joints::

    tow:      fixed base --prismatic x--> tow carrier (velocity motor at the towing speed)
    trailer:  free base = body (mass, inertia at its centre of gravity)
                 --prismatic z--> left hub  --revolute y--> left wheel
                                            [--prismatic z--> left axle-mode mass]
                 --prismatic z--> right hub --revolute y--> right wheel
                                            [--prismatic z--> right axle-mode mass]
    hitch:    a point-to-point (spherical) constraint between the carrier and the body

The trailer body is free in all six directions; the hitch carries it at the
towing point (ball joint: pitch, roll and yaw are free about it). The
suspensions are linear spring-dampers across the hub joints (torque-control
commands each step); the wheels spin freely. Tyre forces are computed in numpy
(:mod:`roadtex.vehicle.tyre`) and applied to the wheel links, the moment as a
pure force couple (:func:`apply_wrench`), so that no reaction of the tyre's
moment falls on the hub, as a joint motor torque would make it.

Geometry (static design position, body level): the body frame is at the centre
of gravity, x forward, y left, z up. The axle lies ``cg_ahead_of_axle_m``
behind it; the hitch ``hitch_ahead_of_axle_m`` ahead of the axle at
``hitch_height_m`` above the ground; the wheels ``track_m`` apart.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from roadtex.vehicle.quarter_car import GRAVITY_M_S2, QuarterCarParams

# The carrier only moves the towing point; heavy enough that hitch forces do not
# make the velocity motor's constraint stiff against it.
_CARRIER_MASS_KG = 1000.0
_CARRIER_MAX_FORCE_N = 1e7
# ../shared/notes/pybullet.md: the constraint default of 500 N cannot hold a trailer.
_HITCH_MAX_FORCE_N = 1e7
_MAX_JOINT_VELOCITY = 1e4
# A locked wheel's brake: a joint motor at zero speed with this torque limit (a tyre's friction moment
# about the axle is at most mu Fz r, a few kN m).
_BRAKE_MAX_TORQUE_N_M = 1e7
# Inertia of a hub link (its vertical motion only matters; any small positive value).
_HUB_INERTIA_KG_M2 = 0.1
# Lever arm of the force couple that applies a tyre moment (any length gives the
# same pure moment; 1 m keeps the forces of the order of the moment).
_COUPLE_ARM_M = 1.0
WHEELS = ("left", "right")


def _cross(a, b):
    # Three-vectors as plain floats: numpy's cross costs more than the tyre's lookups here.
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def apply_wrench(pb, client, body: int, link: int, centre, force, torque) -> None:
    """Apply ``force`` at ``centre`` and the moment ``torque`` (world axes) to a link.

    The moment goes on as a couple of two opposite forces at ``centre +- d``
    with ``d`` perpendicular to it: ``2 d x F = T``. pybullet's external
    torques on multibody links have had frame bugs; forces at world points are
    unambiguous.
    """
    c = [float(v) for v in centre]
    pb.applyExternalForce(body, link, [float(v) for v in force], c, pb.WORLD_FRAME, physicsClientId=client)
    t = [float(v) for v in torque]
    tn = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
    if tn == 0.0:
        return
    # Any unit vector perpendicular to the moment.
    helper = (1.0, 0.0, 0.0) if abs(t[0]) < 0.9 * tn else (0.0, 1.0, 0.0)
    d = _cross(t, helper)
    scale = _COUPLE_ARM_M / math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    d = (d[0] * scale, d[1] * scale, d[2] * scale)
    f = _cross(t, d)
    k = 1.0 / (2.0 * _COUPLE_ARM_M ** 2)
    f = [f[0] * k, f[1] * k, f[2] * k]
    pb.applyExternalForce(body, link, f, [c[0] + d[0], c[1] + d[1], c[2] + d[2]], pb.WORLD_FRAME,
                          physicsClientId=client)
    pb.applyExternalForce(body, link, [-f[0], -f[1], -f[2]], [c[0] - d[0], c[1] - d[1], c[2] - d[2]],
                          pb.WORLD_FRAME, physicsClientId=client)


@dataclasses.dataclass(frozen=True)
class TrailerParams:
    """Masses, geometry and suspension of the trailer (SI units).

    Attributes
    ----------
    body_mass_kg : float
        Sprung mass: frame, body and load.
    body_inertia_kg_m2 : tuple of 3 floats
        Roll, pitch and yaw inertia of the body about its centre of gravity.
    cg_ahead_of_axle_m, cg_height_m : float
        Centre of gravity ahead of the axle and above the ground (static).
    hitch_ahead_of_axle_m, hitch_height_m : float
        Hitch ball ahead of the axle and above the ground.
    track_m : float
        Distance between the wheel centres.
    unsprung_mass_kg, wheel_mass_kg, wheel_spin_inertia_kg_m2 : float
        Per wheel: the hub and its share of the axle plus the wheel; the
        spinning part (rim and tyre) and its spin inertia.
    spring_N_per_m, damper_Ns_per_m : float
        Per wheel, linear, at the wheel.
    axle_mode_Hz, axle_mode_mass_kg, axle_mode_damping_ratio : float
        A structural mode of the axle at each hub (optional; 0 Hz: none): a
        modal mass, part of the hub's own mass, on a spring and damper to the
        hub tuned to ``axle_mode_Hz`` with ``axle_mode_damping_ratio`` of
        critical (an axle beam or hub carrier bending at tens of hertz). The
        static loads are unchanged; the wheel forces see the mode where the
        road excites it. Not part of the study's trailer config: the measured
        world's effect and the diagnosis's extension set it.
    """

    body_mass_kg: float
    body_inertia_kg_m2: tuple
    cg_ahead_of_axle_m: float
    cg_height_m: float
    hitch_ahead_of_axle_m: float
    hitch_height_m: float
    track_m: float
    unsprung_mass_kg: float
    wheel_mass_kg: float
    wheel_spin_inertia_kg_m2: float
    spring_N_per_m: float
    damper_Ns_per_m: float
    axle_mode_Hz: float = 0.0
    axle_mode_mass_kg: float = 0.0
    axle_mode_damping_ratio: float = 0.05

    def __post_init__(self):
        inertia = tuple(float(v) for v in self.body_inertia_kg_m2)
        object.__setattr__(self, "body_inertia_kg_m2", inertia)
        if len(inertia) != 3 or not all(math.isfinite(v) and v > 0 for v in inertia):
            raise ValueError(f"trailer parameter body_inertia_kg_m2 must be three positive numbers, got {inertia}")
        for f in dataclasses.fields(self):
            if f.name == "body_inertia_kg_m2":
                continue
            v = getattr(self, f.name)
            if not math.isfinite(v) or v < 0 or (v == 0 and f.name not in ("damper_Ns_per_m", "cg_ahead_of_axle_m")
                                                   and not f.name.startswith("axle_mode_")):
                raise ValueError(f"trailer parameter {f.name} must be positive, got {v}")
        if self.wheel_mass_kg >= self.unsprung_mass_kg:
            raise ValueError("trailer parameter wheel_mass_kg is part of unsprung_mass_kg and must be smaller")
        if self.has_axle_mode and not 0 < self.axle_mode_mass_kg < self.unsprung_mass_kg - self.wheel_mass_kg:
            raise ValueError("trailer parameter axle_mode_mass_kg must be > 0 and part of the hub's mass "
                             f"(unsprung_mass_kg - wheel_mass_kg = {self.unsprung_mass_kg - self.wheel_mass_kg:g} kg), "
                             f"got {self.axle_mode_mass_kg}")
        if not self.cg_ahead_of_axle_m < self.hitch_ahead_of_axle_m:
            raise ValueError("trailer parameter cg_ahead_of_axle_m must be smaller than hitch_ahead_of_axle_m "
                             "(the centre of gravity lies between axle and hitch)")

    @property
    def has_axle_mode(self) -> bool:
        return self.axle_mode_Hz > 0

    @classmethod
    def from_config(cls, cfg: dict) -> "TrailerParams":
        names = [f.name for f in dataclasses.fields(cls)]
        optional = {f.name for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING}
        missing = [n for n in names if n not in cfg and n not in optional]
        if missing:
            raise ValueError(f"trailer config lacks {missing}")
        unknown = [k for k in cfg if k not in names]
        if unknown:
            raise ValueError(f"unknown trailer parameter {unknown[0]!r}; expected {names}")
        return cls(**{n: (tuple(cfg[n]) if n == "body_inertia_kg_m2" else float(cfg[n])) for n in names if n in cfg})

    @property
    def hitch_load_N(self) -> float:
        """Static vertical load on the hitch (the drawbar's nose weight)."""
        return self.body_mass_kg * GRAVITY_M_S2 * self.cg_ahead_of_axle_m / self.hitch_ahead_of_axle_m

    @property
    def spring_load_N(self) -> float:
        """Static load on one suspension spring (half the body's axle load)."""
        return 0.5 * (self.body_mass_kg * GRAVITY_M_S2 - self.hitch_load_N)

    @property
    def wheel_load_N(self) -> float:
        """Static load of one wheel on the road."""
        return self.spring_load_N + self.unsprung_mass_kg * GRAVITY_M_S2

    def quarter_car(self) -> QuarterCarParams:
        """The quarter car of this trailer: one wheel, its suspension, and the body
        mass that suspension carries at rest."""
        return QuarterCarParams(
            sprung_mass_kg=self.spring_load_N / GRAVITY_M_S2, unsprung_mass_kg=self.unsprung_mass_kg,
            wheel_mass_kg=self.wheel_mass_kg, wheel_spin_inertia_kg_m2=self.wheel_spin_inertia_kg_m2,
            spring_N_per_m=self.spring_N_per_m, damper_Ns_per_m=self.damper_Ns_per_m)


@dataclasses.dataclass
class VehicleRun:
    """Per-step record of a run (SI units, world axes unless stated).

    Attributes
    ----------
    time_s : ndarray (n,)
    wheels : tuple of str
    wheel_x_m, wheel_y_m, wheel_z_m, wheel_angle_rad : dict of ndarray (n,)
        Wheel centre and cumulative spin angle per wheel.
    wft : dict of ndarray (n, 6)
        ``[Fx, Fy, Fz, Mx, My, Mz]`` per wheel in wheel-force-transducer axes
        (road on wheel, at the wheel centre; :mod:`roadtex.vehicle.tyre`).
    in_contact : dict of ndarray (n,) of bool
    body_z_m, body_roll_rad, body_pitch_rad : ndarray (n,)
    stable : bool
    message : str
    """

    time_s: np.ndarray
    wheels: tuple
    wheel_x_m: dict
    wheel_y_m: dict
    wheel_z_m: dict
    wheel_angle_rad: dict
    wft: dict
    in_contact: dict
    body_z_m: np.ndarray
    body_roll_rad: np.ndarray
    body_pitch_rad: np.ndarray
    stable: bool
    message: str


class Trailer:
    """The trailer on two tyres, towed along x.

    Parameters
    ----------
    params : TrailerParams
    tyres : dict
        ``{"left": tyre, "right": tyre}``; each with
        ``step(dt, position, rotation, velocity, angular_velocity) -> ContactForces``,
        ``radius_m`` and, for the WFT channels, ``last.wft`` after a step
        (:class:`roadtex.vehicle.contact.TyreOnRoad`).
    tyre_stiffness_N_per_m : float
        Used only to start the trailer near its static equilibrium.
    axle_x_m : float
        Start position of the axle along x.
    left_wheel_y_m : float
        Lateral position of the left wheel's track; the right one is ``track_m`` to its right.
    ground_heights_m : dict
        Road height under each wheel at the start.
    """

    def __init__(self, params: TrailerParams, tyres: dict, tyre_stiffness_N_per_m: float, axle_x_m: float,
                 left_wheel_y_m: float, ground_heights_m: dict):
        import pybullet as pb

        missing = [w for w in WHEELS if w not in tyres or w not in ground_heights_m]
        if missing:
            raise ValueError(f"the trailer needs a tyre and a start height for wheels {missing}")
        self.pb, self.params, self.tyres = pb, params, tyres
        p = params
        self.client = c = pb.connect(pb.DIRECT)
        pb.setGravity(0, 0, -GRAVITY_M_S2, physicsClientId=c)
        pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1, numSubSteps=0, physicsClientId=c)
        y_centre = left_wheel_y_m - 0.5 * p.track_m
        ground = 0.5 * (ground_heights_m["left"] + ground_heights_m["right"])
        deflection = {w: p.wheel_load_N / tyre_stiffness_N_per_m for w in WHEELS}
        # Body level at the start; the hubs sit at the statically deflected wheel centres.
        cg = np.array([axle_x_m + p.cg_ahead_of_axle_m, y_centre, ground + p.cg_height_m])
        self.spring_preload_m = p.spring_load_N / p.spring_N_per_m
        hub_rel = {}
        for w, side in zip(WHEELS, (1.0, -1.0)):
            z_wheel = ground_heights_m[w] + tyres[w].radius_m - deflection[w]
            hub_rel[w] = np.array([-p.cg_ahead_of_axle_m, side * 0.5 * p.track_m, z_wheel - cg[2]])
        # Joint coordinate 0 is the design position of each hub (mean of the two); the
        # start offsets go into the joint state.
        z_design = 0.5 * (hub_rel["left"][2] + hub_rel["right"][2])
        self._hub_design = {w: np.array([hub_rel[w][0], hub_rel[w][1], z_design]) for w in WHEELS}
        hub_mass = p.unsprung_mass_kg - p.wheel_mass_kg
        # Links in depth-first order (pybullet numbers them so): per side the hub on its vertical joint,
        # the wheel spinning on it and, with an axle mode, the modal mass on its own vertical joint from
        # the hub, which leaves the hub's mass (the unsprung mass is unchanged).
        m_s = p.axle_mode_mass_kg if p.has_axle_mode else 0.0
        masses, positions, parents, axes, types = [], [], [], [], []
        self.hub_joint, self.wheel_link, self.mode_joint = {}, {}, {}
        for w in WHEELS:
            hub = len(masses)
            self.hub_joint[w], self.wheel_link[w] = hub, hub + 1
            masses += [hub_mass - m_s, p.wheel_mass_kg]
            positions += [self._hub_design[w].tolist(), [0, 0, 0]]
            parents += [0, hub + 1]
            axes += [[0, 0, 1], [0, 1, 0]]
            types += [pb.JOINT_PRISMATIC, pb.JOINT_REVOLUTE]
            if m_s:
                self.mode_joint[w] = len(masses)
                masses.append(m_s)
                positions.append([0, 0, 0])
                parents.append(hub + 1)
                axes.append([0, 0, 1])
                types.append(pb.JOINT_PRISMATIC)
        n_links = len(masses)
        self.body = pb.createMultiBody(
            baseMass=p.body_mass_kg, basePosition=cg.tolist(), baseOrientation=[0, 0, 0, 1],
            baseCollisionShapeIndex=-1, baseVisualShapeIndex=-1,
            linkMasses=masses, linkCollisionShapeIndices=[-1] * n_links, linkVisualShapeIndices=[-1] * n_links,
            linkPositions=positions, linkOrientations=[[0, 0, 0, 1]] * n_links,
            linkInertialFramePositions=[[0, 0, 0]] * n_links,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n_links,
            linkParentIndices=parents, linkJointTypes=types, linkJointAxis=axes, physicsClientId=c)
        for w in WHEELS:
            got = pb.getJointInfo(self.body, self.wheel_link[w], physicsClientId=c)[16]
            if got != self.hub_joint[w]:
                raise RuntimeError(f"pybullet numbered the trailer's links otherwise than listed ({w} wheel)")
        i_w = p.wheel_spin_inertia_kg_m2
        inertias = {-1: list(p.body_inertia_kg_m2)}
        for w in WHEELS:
            inertias[self.hub_joint[w]] = [_HUB_INERTIA_KG_M2] * 3
            inertias[self.wheel_link[w]] = [0.5 * i_w, i_w, 0.5 * i_w]
            if w in self.mode_joint:
                inertias[self.mode_joint[w]] = [_HUB_INERTIA_KG_M2] * 3
        self._hubs = [self.hub_joint[w] for w in WHEELS]
        self._wheels = [self.wheel_link[w] for w in WHEELS]
        for link in inertias:
            pb.changeDynamics(self.body, link, linearDamping=0, angularDamping=0, jointDamping=0,
                              maxJointVelocity=_MAX_JOINT_VELOCITY, physicsClientId=c)
        # A separate call: pybullet 3.2.7 drops localInertiaDiagonal given with the damping settings.
        for link, inertia in inertias.items():
            pb.changeDynamics(self.body, link, localInertiaDiagonal=inertia, physicsClientId=c)
            got = pb.getDynamicsInfo(self.body, link, physicsClientId=c)[2]
            if not np.allclose(got, inertia):
                raise RuntimeError(f"pybullet did not take the inertia of trailer link {link}: {got} for {inertia}")
        for j in range(n_links):
            pb.setJointMotorControl2(self.body, j, pb.VELOCITY_CONTROL, force=0, physicsClientId=c)
        for w in WHEELS:
            pb.resetJointState(self.body, self.hub_joint[w], hub_rel[w][2] - z_design, physicsClientId=c)
        if p.has_axle_mode:
            omega = 2 * math.pi * p.axle_mode_Hz
            self._mode_k = p.axle_mode_mass_kg * omega ** 2
            self._mode_c = 2 * p.axle_mode_damping_ratio * p.axle_mode_mass_kg * omega
            # Joint coordinate 0 is the unloaded spring: the modal mass starts at its static sag.
            for j in self.mode_joint.values():
                pb.resetJointState(self.body, j, -p.axle_mode_mass_kg * GRAVITY_M_S2 / self._mode_k,
                                   physicsClientId=c)
        # The towing point: a carrier on a prismatic x joint, at the hitch ball.
        hitch_rel = np.array([p.hitch_ahead_of_axle_m - p.cg_ahead_of_axle_m, 0.0, p.hitch_height_m - p.cg_height_m])
        hitch_world = cg + hitch_rel
        self.tow = pb.createMultiBody(
            baseMass=0, basePosition=[0, 0, 0], linkMasses=[_CARRIER_MASS_KG], linkCollisionShapeIndices=[-1],
            linkVisualShapeIndices=[-1], linkPositions=[[0, float(hitch_world[1]), float(hitch_world[2])]],
            linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
            linkJointTypes=[pb.JOINT_PRISMATIC], linkJointAxis=[[1, 0, 0]], physicsClientId=c)
        pb.changeDynamics(self.tow, 0, linearDamping=0, angularDamping=0, jointDamping=0,
                          maxJointVelocity=_MAX_JOINT_VELOCITY, physicsClientId=c)
        pb.changeDynamics(self.tow, 0, localInertiaDiagonal=[1.0, 1.0, 1.0], physicsClientId=c)
        pb.resetJointState(self.tow, 0, float(hitch_world[0]), physicsClientId=c)
        self.hitch = pb.createConstraint(self.tow, 0, self.body, -1, pb.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0],
                                         hitch_rel.tolist(), physicsClientId=c)
        pb.changeConstraint(self.hitch, maxForce=_HITCH_MAX_FORCE_N, physicsClientId=c)
        self._hitch_rel = hitch_rel

    def close(self):
        if self.pb.isConnected(self.client):
            self.pb.disconnect(self.client)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _suspension(self, lead_s: float) -> dict:
        """Spring-damper force of each suspension (positive pushes hub down, body up)
        at the state predicted ``lead_s`` ahead."""
        k, cd = self.params.spring_N_per_m, self.params.damper_Ns_per_m
        states = self.pb.getJointStates(self.body, self._hubs, physicsClientId=self.client)
        out = {}
        for w, (q, qd, *_rest) in zip(WHEELS, states):
            # q rises when the hub rises relative to the body: the suspension compresses.
            compression = q + self.spring_preload_m
            out[w] = (k * compression, k * (compression + lead_s * qd) + cd * qd)
        return out

    def hitch_error_m(self) -> float:
        """Distance between the towing point and the hitch ball on the body."""
        pb, c = self.pb, self.client
        tow = np.array(pb.getLinkState(self.tow, 0, computeForwardKinematics=1, physicsClientId=c)[0])
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return float(np.linalg.norm(np.asarray(pos) + rot @ self._hitch_rel - tow))

    def run(self, speed_m_s: float, duration_s: float, dt_s: float, max_travel_m: float = 0.15,
            max_tilt_rad: float = 0.5, max_hitch_error_m: float = 0.01, progress=None,
            wheel_start_angle_rad: dict | None = None, locked_wheels: bool = False) -> VehicleRun:
        """Tow at constant speed for ``duration_s``; record every step.

        ``wheel_start_angle_rad``: each wheel's joint angle at the start (0 by
        default; it matters only to a tyre that is not round, a run-out).

        ``locked_wheels``: both wheels held at their start angle (a joint
        motor at zero speed), so the tyres slide over the road and the
        longitudinal force is the friction, ``Fx = -mu Fz``: the locked-wheel
        skid test (ASTM E274's principle), which shows a change of friction
        that free rolling cannot.

        The run stops early, flagged unstable, when a state is not finite, a
        suspension travels more than ``max_travel_m`` from its static position,
        the body rolls or pitches more than ``max_tilt_rad``, the hitch opens by
        more than ``max_hitch_error_m`` or a tyre refuses its input.
        """
        pb, c = self.pb, self.client
        pb.setTimeStep(dt_s, physicsClientId=c)
        pb.resetBaseVelocity(self.body, [speed_m_s, 0, 0], [0, 0, 0], physicsClientId=c)
        start = wheel_start_angle_rad or {}
        for w in WHEELS:
            spin = 0.0 if locked_wheels else speed_m_s / self.tyres[w].radius_m
            pb.resetJointState(self.body, self.wheel_link[w], float(start.get(w, 0.0)), spin, physicsClientId=c)
            # A brake that holds: the motor's limit far above any tyre's friction moment about the axle.
            pb.setJointMotorControl2(self.body, self.wheel_link[w], pb.VELOCITY_CONTROL, targetVelocity=0.0,
                                     force=_BRAKE_MAX_TORQUE_N_M if locked_wheels else 0.0, physicsClientId=c)
        pb.resetJointState(self.tow, 0, pb.getJointState(self.tow, 0, physicsClientId=c)[0], speed_m_s,
                           physicsClientId=c)
        pb.setJointMotorControl2(self.tow, 0, pb.VELOCITY_CONTROL, targetVelocity=speed_m_s,
                                 force=_CARRIER_MAX_FORCE_N, physicsClientId=c)
        starts = pb.getLinkStates(self.body, self._wheels, computeForwardKinematics=1, physicsClientId=c)
        for w, ls in zip(WHEELS, starts):
            if hasattr(self.tyres[w], "settle"):
                # Tyre belt and ring at rest under the start pose: no switch-on transient.
                self.tyres[w].settle(np.array(ls[0]), np.array(pb.getMatrixFromQuaternion(ls[1])).reshape(3, 3))
        n = int(round(duration_s / dt_s))
        t = np.full(n, np.nan)
        rec = {name: {w: np.full(n, np.nan) for w in WHEELS} for name in ("x", "y", "z", "angle")}
        wft = {w: np.full((n, 6), np.nan) for w in WHEELS}
        contact = {w: np.zeros(n, dtype=bool) for w in WHEELS}
        body = {k: np.full(n, np.nan) for k in ("z", "roll", "pitch")}
        stable, message, done = True, "ok", n
        report_every = max(1, n // 20)
        for i in range(n):
            pos_b, orn_b = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
            roll, pitch, _ = pb.getEulerFromQuaternion(orn_b)
            links = pb.getLinkStates(self.body, self._wheels, computeLinkVelocity=1, computeForwardKinematics=1,
                                    physicsClientId=c)
            angles = pb.getJointStates(self.body, self._wheels, physicsClientId=c)
            forces = {}
            try:
                for w, ls, js in zip(WHEELS, links, angles):
                    pos, orn, vel, omega = np.array(ls[0]), ls[1], np.array(ls[6]), np.array(ls[7])
                    if not (np.isfinite(pos).all() and np.isfinite(vel).all() and np.isfinite(omega).all()):
                        raise FloatingPointError(f"non-finite state of the {w} wheel")
                    rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
                    # Mid-step prediction of the position (zero-order hold of the force:
                    # quarter_car.py explains the half-step lag this avoids).
                    f = self.tyres[w].step(dt_s, pos + 0.5 * dt_s * vel, rot, vel, omega)
                    forces[w] = (pos, f)
                    rec["x"][w][i], rec["y"][w][i], rec["z"][w][i] = pos
                    rec["angle"][w][i] = js[0]
                    last = getattr(self.tyres[w], "last", None)
                    if last is not None:
                        wft[w][i] = last.wft
                    contact[w][i] = f.in_contact
            except (ValueError, FloatingPointError) as exc:
                stable, message, done = False, f"t = {i * dt_s:.4f} s: {exc}", i
                break
            t[i] = i * dt_s
            body["z"][i], body["roll"][i], body["pitch"][i] = pos_b[2], roll, pitch
            susp = self._suspension(0.5 * dt_s)
            travel = max(abs(f_now / self.params.spring_N_per_m - self.spring_preload_m)
                         for f_now, _ in susp.values())
            problem = None
            if not np.isfinite([pos_b[2], roll, pitch]).all():
                problem = "non-finite body state"
            elif travel > max_travel_m:
                problem = f"suspension travel {travel:.3f} m"
            elif max(abs(roll), abs(pitch)) > max_tilt_rad:
                problem = f"body tilted by {math.degrees(max(abs(roll), abs(pitch))):.1f} deg"
            elif i % report_every == 0 and self.hitch_error_m() > max_hitch_error_m:
                problem = f"hitch opened by {self.hitch_error_m() * 1e3:.1f} mm"
            if problem:
                stable, message, done = False, f"{problem} at t = {i * dt_s:.4f} s", i + 1
                break
            if self.mode_joint:
                modes = pb.getJointStates(self.body, list(self.mode_joint.values()), physicsClientId=c)
                for j, (q, qd, *_rest) in zip(self.mode_joint.values(), modes):
                    # Mid-step prediction as for the suspensions (zero-order hold of the force).
                    pb.setJointMotorControl2(self.body, j, pb.TORQUE_CONTROL,
                                             force=-(self._mode_k * (q + 0.5 * dt_s * qd) + self._mode_c * qd),
                                             physicsClientId=c)
            for w in WHEELS:
                pb.setJointMotorControl2(self.body, self.hub_joint[w], pb.TORQUE_CONTROL, force=-susp[w][1],
                                         physicsClientId=c)
                pos, f = forces[w]
                apply_wrench(pb, c, self.body, self.wheel_link[w], pos, f.force_world_N, f.torque_world_Nm)
            pb.stepSimulation(physicsClientId=c)
            if progress is not None and i % report_every == 0:
                progress(i, n)
        sl = slice(0, done)
        return VehicleRun(
            time_s=t[sl], wheels=WHEELS,
            wheel_x_m={w: rec["x"][w][sl] for w in WHEELS}, wheel_y_m={w: rec["y"][w][sl] for w in WHEELS},
            wheel_z_m={w: rec["z"][w][sl] for w in WHEELS},
            wheel_angle_rad={w: rec["angle"][w][sl] for w in WHEELS},
            wft={w: wft[w][sl] for w in WHEELS}, in_contact={w: contact[w][sl] for w in WHEELS},
            body_z_m=body["z"][sl], body_roll_rad=body["roll"][sl], body_pitch_rad=body["pitch"][sl],
            stable=stable, message=message)
