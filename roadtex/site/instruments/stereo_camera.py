"""Camera model and rig geometry of the virtual stereo rig (a Point Grey Chameleon pair).

Conventions are OpenCV's throughout, so a calibration of the rendered images
can be compared with the truth written here without any change of sign:

* camera frame: x to the right of the image, y down the image, z forward
  along the optical axis;
* a world point X projects to ``pixel = K * distort(x / z, y / z)`` with the
  Brown model ``dist = [k1, k2, p1, p2, k3]`` (as ``cv2.projectPoints``);
* pixel centres sit at integer coordinates (column ``u``, row ``v``);
* a pose is world-from-camera, ``X_world = R_wc @ X_cam + t_wc``;
* stereo extrinsics follow ``cv2.stereoCalibrate``:
  ``X_right = R @ X_left + T``.

Rig frame: origin midway between the two optical centres, axes those of a
camera without toe-in (x from the left camera to the right camera, y down the
image, z along the mean viewing direction). Over the road the rig looks
straight down with image x across the track (pointing to the right of the
direction of travel, i.e. section -y) and image y along the track pointing
backwards (section -x), so the image top is the direction of travel and the
long side of the field spans the road width.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

# Point Grey Chameleon CMLN-13S2M with a 6 mm lens (the thesis's rig).
CHAMELEON_WIDTH_PX = 1296
CHAMELEON_HEIGHT_PX = 964
CHAMELEON_PIXEL_PITCH_M = 3.75e-6
LENS_FOCAL_LENGTH_M = 6.0e-3
# A real sensor is never centred on the lens axis exactly: a few pixels off.
NOMINAL_PRINCIPAL_OFFSET_PX = (2.5, -3.0)
# Mild barrel distortion of a 6 mm C-mount lens on a 1/3" sensor.
NOMINAL_DISTORTION = (-0.10, 0.05, 4.0e-4, -3.0e-4, 0.0)

DEFAULT_BASELINE_M = 0.12
DEFAULT_MOUNT_HEIGHT_M = 0.5

# Newton iterations inverting the lens distortion: quadratic convergence reaches
# machine precision in 4-5 steps for distortion this mild; the cap only guards odd inputs.
_UNDISTORT_ITERATIONS = 10
# Newton stops once no normalised coordinate moves more than this (1e-13 is ~2e-10 px at f = 1600 px).
_UNDISTORT_TOLERANCE = 1e-13

# World-from-rig rotation of a rig looking straight down at the road (columns are
# the rig axes in the section frame): x -> -y (road right), y -> -x (backwards), z -> -z (down).
R_ROAD_LOOKING_DOWN = np.array([[0.0, -1.0, 0.0],
                                [-1.0, 0.0, 0.0],
                                [0.0, 0.0, -1.0]])


def rot_x(angle: float) -> np.ndarray:
    """Rotation matrix about x by ``angle`` radians (right-handed)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation matrix about y by ``angle`` radians (right-handed)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation matrix about z by ``angle`` radians (right-handed)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def distort_normalized(x: np.ndarray, y: np.ndarray, dist) -> tuple[np.ndarray, np.ndarray]:
    """Apply the Brown distortion ``[k1, k2, p1, p2, k3]`` to normalised coordinates."""
    k1, k2, p1, p2, k3 = (float(d) for d in dist)
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return xd, yd


def undistort_normalized(xd: np.ndarray, yd: np.ndarray, dist, iterations: int = _UNDISTORT_ITERATIONS,
                         tolerance: float = _UNDISTORT_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """Invert :func:`distort_normalized` by Newton's method.

    Own iteration rather than ``cv2.undistortPoints``, whose default stopping
    rule (5 fixed-point steps) leaves errors of the order of 1e-3 px in the
    image corners; Newton with the analytic Jacobian converges quadratically.
    """
    k1, k2, p1, p2, k3 = (float(d) for d in dist)
    xd = np.asarray(xd, dtype=np.float64)
    yd = np.asarray(yd, dtype=np.float64)
    x, y = xd.copy(), yd.copy()
    for _ in range(iterations):
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        d_radial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)
        fx = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) - xd
        fy = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y - yd
        j11 = radial + 2.0 * x * x * d_radial + 2.0 * p1 * y + 6.0 * p2 * x
        j22 = radial + 2.0 * y * y * d_radial + 6.0 * p1 * y + 2.0 * p2 * x
        j12 = 2.0 * x * y * d_radial + 2.0 * p1 * x + 2.0 * p2 * y
        det = j11 * j22 - j12 * j12
        step_x = (j22 * fx - j12 * fy) / det
        step_y = (j11 * fy - j12 * fx) / det
        x -= step_x
        y -= step_y
        if max(np.abs(step_x).max(initial=0.0), np.abs(step_y).max(initial=0.0)) < tolerance:
            break
    return x, y


@dataclasses.dataclass(frozen=True)
class CameraSpec:
    """Nominal intrinsics of a camera model and its manufacturing tolerances.

    Attributes
    ----------
    width_px, height_px : int
        Sensor size in pixels.
    pixel_pitch_m : float
        Pixel size.
    focal_length_m : float
        Lens focal length; ``f_px = focal_length_m / pixel_pitch_m``.
    principal_offset_px : (float, float)
        Nominal principal point relative to the image centre ``((W-1)/2, (H-1)/2)``.
    dist : tuple of 5 floats
        Nominal Brown distortion ``[k1, k2, p1, p2, k3]``.
    focal_tolerance : float
        Relative half-range of the manufactured focal length (uniform).
    principal_tolerance_px : float
        Half-range of the manufactured principal point in each axis (uniform).
    distortion_tolerance : float
        Relative half-range of each manufactured distortion coefficient (uniform).
    """

    width_px: int = CHAMELEON_WIDTH_PX
    height_px: int = CHAMELEON_HEIGHT_PX
    pixel_pitch_m: float = CHAMELEON_PIXEL_PITCH_M
    focal_length_m: float = LENS_FOCAL_LENGTH_M
    principal_offset_px: tuple[float, float] = NOMINAL_PRINCIPAL_OFFSET_PX
    dist: tuple[float, float, float, float, float] = NOMINAL_DISTORTION
    focal_tolerance: float = 0.01
    principal_tolerance_px: float = 10.0
    distortion_tolerance: float = 0.20

    @property
    def size(self) -> tuple[int, int]:
        return (self.width_px, self.height_px)

    @property
    def focal_px(self) -> float:
        return self.focal_length_m / self.pixel_pitch_m

    def nominal_K(self) -> np.ndarray:
        """Camera matrix of the nominal design."""
        cx = 0.5 * (self.width_px - 1) + self.principal_offset_px[0]
        cy = 0.5 * (self.height_px - 1) + self.principal_offset_px[1]
        f = self.focal_px
        return np.array([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]])

    def draw(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A manufactured camera's true ``K`` and ``dist`` around the nominal values.

        Square pixels are kept (fx = fy): the focal error is the lens's, and the
        sensor's pixel aspect is exact to far below what calibration resolves.
        """
        K = self.nominal_K()
        f = K[0, 0] * (1.0 + rng.uniform(-self.focal_tolerance, self.focal_tolerance))
        c = K[:2, 2] + rng.uniform(-self.principal_tolerance_px, self.principal_tolerance_px, 2)
        K = np.array([[f, 0.0, c[0]], [0.0, f, c[1]], [0.0, 0.0, 1.0]])
        dist = np.asarray(self.dist, dtype=np.float64) * (
            1.0 + rng.uniform(-self.distortion_tolerance, self.distortion_tolerance, 5))
        return K, dist


@dataclasses.dataclass(frozen=True, eq=False)
class Camera:
    """A pinhole camera with Brown distortion and a pose (OpenCV conventions).

    Attributes
    ----------
    K : ndarray (3, 3)
        Camera matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` in pixels.
    dist : ndarray (5,)
        ``[k1, k2, p1, p2, k3]``.
    size : (int, int)
        Image ``(width, height)`` in pixels.
    R_wc : ndarray (3, 3)
        World-from-camera rotation.
    t_wc : ndarray (3,)
        Optical centre in the world frame (metres).
    """

    K: np.ndarray
    dist: np.ndarray
    size: tuple[int, int] = (CHAMELEON_WIDTH_PX, CHAMELEON_HEIGHT_PX)
    R_wc: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(3))
    t_wc: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        object.__setattr__(self, "K", np.asarray(self.K, dtype=np.float64).reshape(3, 3))
        object.__setattr__(self, "dist", np.asarray(self.dist, dtype=np.float64).reshape(5))
        object.__setattr__(self, "R_wc", np.asarray(self.R_wc, dtype=np.float64).reshape(3, 3))
        object.__setattr__(self, "t_wc", np.asarray(self.t_wc, dtype=np.float64).reshape(3))
        object.__setattr__(self, "size", (int(self.size[0]), int(self.size[1])))

    @classmethod
    def nominal(cls, spec: CameraSpec = CameraSpec()) -> "Camera":
        """The design camera of ``spec`` at the world origin."""
        return cls(spec.nominal_K(), np.asarray(spec.dist, dtype=np.float64), spec.size)

    @classmethod
    def manufactured(cls, rng: np.random.Generator, spec: CameraSpec = CameraSpec()) -> "Camera":
        """One manufactured camera: intrinsics drawn within the tolerances of ``spec``."""
        K, dist = spec.draw(rng)
        return cls(K, dist, spec.size)

    @property
    def width(self) -> int:
        return self.size[0]

    @property
    def height(self) -> int:
        return self.size[1]

    @property
    def R_cw(self) -> np.ndarray:
        """Camera-from-world rotation (``cv2.projectPoints``'s ``rvec`` as a matrix)."""
        return self.R_wc.T

    @property
    def t_cw(self) -> np.ndarray:
        """Camera-from-world translation (``cv2.projectPoints``'s ``tvec``)."""
        return -self.R_wc.T @ self.t_wc

    def with_pose(self, R_wc: np.ndarray, t_wc: np.ndarray) -> "Camera":
        """The same camera (intrinsics) at another pose."""
        return dataclasses.replace(self, R_wc=np.asarray(R_wc, dtype=np.float64),
                                   t_wc=np.asarray(t_wc, dtype=np.float64))

    def to_camera(self, X_world: np.ndarray) -> np.ndarray:
        """Points ``(..., 3)`` from the world frame to the camera frame."""
        X = np.asarray(X_world, dtype=np.float64)
        return (X - self.t_wc) @ self.R_wc

    def project(self, X_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates ``(u, v)`` of world points ``(..., 3)``, distortion included.

        Points on or behind the camera plane (z <= 0) give NaN.
        """
        Xc = self.to_camera(X_world)
        z = Xc[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.where(z > 0, Xc[..., 0] / z, np.nan)
            y = np.where(z > 0, Xc[..., 1] / z, np.nan)
        return self.normalized_to_pixels(x, y)

    def normalized_to_pixels(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels of ideal (undistorted) normalised coordinates ``x = X/Z, y = Y/Z``."""
        xd, yd = distort_normalized(x, y, self.dist)
        K = self.K
        return K[0, 0] * xd + K[0, 1] * yd + K[0, 2], K[1, 1] * yd + K[1, 2]

    def pixels_to_normalized(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ideal normalised coordinates of pixels (inverse of :meth:`normalized_to_pixels`)."""
        K = self.K
        yd = (np.asarray(v, dtype=np.float64) - K[1, 2]) / K[1, 1]
        xd = (np.asarray(u, dtype=np.float64) - K[0, 2] - K[0, 1] * yd) / K[0, 0]
        return undistort_normalized(xd, yd, self.dist)

    def camera_rays(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unit ray directions ``(..., 3)`` of pixels in the camera frame."""
        x, y = self.pixels_to_normalized(u, v)
        d = np.stack([x, y, np.ones_like(x)], axis=-1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def pixel_rays(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rays through pixels: ``(origins, directions)``, each ``(..., 3)``.

        Directions are unit vectors; origins are the optical centre.
        """
        d = self.camera_rays(u, v) @ self.R_wc.T
        return np.broadcast_to(self.t_wc, d.shape).copy(), d

    def intrinsics_dict(self) -> dict:
        """JSON-ready true intrinsics."""
        return {"K": self.K.tolist(), "dist": self.dist.tolist(), "width": self.width, "height": self.height,
                "dist_model": "opencv [k1, k2, p1, p2, k3]"}


@dataclasses.dataclass(frozen=True)
class RigPose:
    """Pose of the rig frame in a section frame, from its physical description.

    ``R_wr = Rz(yaw) @ Ry(pitch) @ Rx(roll) @ R_ROAD_LOOKING_DOWN`` (angles about
    the section's z, y and x axes, applied in the rig origin) and
    ``t_wr = (x_along_m, y_lateral_m, height_m)``.
    """

    x_along_m: float
    y_lateral_m: float = 0.0
    height_m: float = DEFAULT_MOUNT_HEIGHT_M
    yaw_rad: float = 0.0
    pitch_rad: float = 0.0
    roll_rad: float = 0.0

    @property
    def R_wr(self) -> np.ndarray:
        return rot_z(self.yaw_rad) @ rot_y(self.pitch_rad) @ rot_x(self.roll_rad) @ R_ROAD_LOOKING_DOWN

    @property
    def t_wr(self) -> np.ndarray:
        return np.array([self.x_along_m, self.y_lateral_m, self.height_m], dtype=np.float64)

    def to_dict(self) -> dict:
        d = {k: float(v) for k, v in dataclasses.asdict(self).items()}
        d.update(R_wr=self.R_wr.tolist(), t_wr=self.t_wr.tolist())
        return d


def rig_pose_over_road(x_along_m: float, y_lateral_m: float = 0.0, height_m: float = DEFAULT_MOUNT_HEIGHT_M,
                       yaw_rad: float = 0.0, pitch_rad: float = 0.0, roll_rad: float = 0.0) -> RigPose:
    """Pose of a rig over a section, looking down, image x across the track.

    Parameters
    ----------
    x_along_m, y_lateral_m : float
        Position of the rig origin in the section frame.
    height_m : float
        Height of the rig origin above the section's z = 0 plane.
    yaw_rad, pitch_rad, roll_rad : float
        Perturbations about the section's z (vertical), y (lateral) and x
        (along-track) axes.

    Returns
    -------
    RigPose
        Use :meth:`StereoRig.cameras_at` for the two camera poses.
    """
    return RigPose(float(x_along_m), float(y_lateral_m), float(height_m), float(yaw_rad), float(pitch_rad),
                   float(roll_rad))


@dataclasses.dataclass(frozen=True, eq=False)
class StereoRig:
    """Two cameras on a bar, toed in symmetrically.

    Attributes
    ----------
    left, right : Camera
        True intrinsics; their poses are in the rig frame (rig-from-camera).
    baseline_m : float
        Distance between the optical centres, along the rig x axis (which is
        the left camera's x axis before toe-in; after it the two differ by
        the toe-in angle).
    toe_in_rad : float
        Rotation of each camera about the rig y axis towards the other.
    mount_height_m : float
        Nominal height of the rig origin above the road.
    """

    left: Camera
    right: Camera
    baseline_m: float = DEFAULT_BASELINE_M
    toe_in_rad: float = 0.0
    mount_height_m: float = DEFAULT_MOUNT_HEIGHT_M

    @classmethod
    def create(cls, rng: np.random.Generator | None = None, spec: CameraSpec = CameraSpec(),
               baseline_m: float = DEFAULT_BASELINE_M, mount_height_m: float = DEFAULT_MOUNT_HEIGHT_M,
               convergence_distance_m: float | None = None) -> "StereoRig":
        """Build a rig.

        Parameters
        ----------
        rng : numpy.random.Generator, optional
            Draws each camera's manufactured intrinsics (left first). None gives
            two nominal cameras.
        spec : CameraSpec
        baseline_m : float
        mount_height_m : float
        convergence_distance_m : float, optional
            Distance along the rig z axis at which the optical axes cross;
            defaults to the mounting height so both fields coincide on the road.
        """
        if baseline_m <= 0 or mount_height_m <= 0:
            raise ValueError("baseline_m and mount_height_m must be positive")
        conv = mount_height_m if convergence_distance_m is None else convergence_distance_m
        toe = float(np.arctan2(0.5 * baseline_m, conv))
        if rng is None:
            cl, cr = Camera.nominal(spec), Camera.nominal(spec)
        else:
            cl, cr = Camera.manufactured(rng, spec), Camera.manufactured(rng, spec)
        half = np.array([0.5 * baseline_m, 0.0, 0.0])
        # The left camera sits at -x and turns its axis towards +x (positive rotation about y).
        cl = cl.with_pose(rot_y(toe), -half)
        cr = cr.with_pose(rot_y(-toe), half)
        return cls(cl, cr, float(baseline_m), toe, float(mount_height_m))

    def cameras_at(self, pose: RigPose | tuple[np.ndarray, np.ndarray]) -> tuple[Camera, Camera]:
        """Left and right cameras with world poses for a rig pose ``(R_wr, t_wr)``."""
        if isinstance(pose, RigPose):
            R_wr, t_wr = pose.R_wr, pose.t_wr
        else:
            R_wr, t_wr = (np.asarray(p, dtype=np.float64) for p in pose)
        return tuple(c.with_pose(R_wr @ c.R_wc, R_wr @ c.t_wc + t_wr) for c in (self.left, self.right))

    def to_dict(self) -> dict:
        """JSON-ready true intrinsics and extrinsics of the rig."""
        R, T = true_stereo_extrinsics(self)
        return {
            "model": "Point Grey Chameleon CMLN-13S2M pair (virtual)",
            "conventions": {
                "camera_frame": "x right, y down, z forward (OpenCV)",
                "pose": "world-from-camera: X_world = R_wc @ X_cam + t_wc",
                "stereo": "cv2.stereoCalibrate: X_right = R @ X_left + T",
                "rig_frame": "origin midway between optical centres; x left-to-right camera, z viewing direction",
                "units": "metres, radians, pixels",
            },
            "left": {**self.left.intrinsics_dict(), "R_rig_cam": self.left.R_wc.tolist(),
                     "t_rig_cam": self.left.t_wc.tolist()},
            "right": {**self.right.intrinsics_dict(), "R_rig_cam": self.right.R_wc.tolist(),
                      "t_rig_cam": self.right.t_wc.tolist()},
            "R": R.tolist(),
            "T": T.tolist(),
            "baseline_m": self.baseline_m,
            "toe_in_rad": self.toe_in_rad,
            "mount_height_m": self.mount_height_m,
        }

    def to_json(self, indent: int | None = 2) -> str:
        """:meth:`to_dict` as a JSON string."""
        return json.dumps(self.to_dict(), indent=indent)


def true_stereo_extrinsics(rig: StereoRig) -> tuple[np.ndarray, np.ndarray]:
    """True ``R, T`` of the pair with ``X_right = R @ X_left + T`` (``cv2.stereoCalibrate``)."""
    R_l, t_l = rig.left.R_wc, rig.left.t_wc
    R_r, t_r = rig.right.R_wc, rig.right.t_wc
    return R_r.T @ R_l, R_r.T @ (t_l - t_r)
