"""A flexible-belt tyre with brush contact elements, in numpy (FTire-like structure).

Structure
---------
A rigid rim carries the belt in three layers, all massless (so every step is a
static solve with implicit-Euler damping, stable at any time step):

1. **Ring mode** (sidewalls and air carrying the belt as a whole): the belt
   ring translates by ``s`` (positive up, away from the road) along ``z_w``
   (see *Axes*) against a spring ``g(s)`` and the damper
   ``ring_damping_N_s_per_m``. ``g`` is *calibrated* at construction (below)
   so that the static vertical stiffness of the tyre on a flat road equals
   ``vertical_stiffness_N_per_m``.
2. **Belt**: ``n_segments`` segments around the circumference, a radial
   deflection ``w`` (positive inwards) relative to the ring, supported by a
   Winkler foundation (``belt_foundation_stiffness_N_per_m2``,
   ``belt_foundation_damping_N_s_per_m2`` per metre of circumference: the
   local sidewall and inflation support) and stiff in bending
   (``belt_bending_stiffness_N_m2``). Each segment is an Euler-Bernoulli beam
   element (cubic Hermite, DOFs ``w`` and ``dw/ds`` at its nodes), so the belt
   shape is smooth and converges fast with ``n_segments``. The belt
   cross-section is rigid: a segment deflects alike across the tread.
3. **Contact elements**: on each segment, ``n_contact_elements`` elements
   along the circumference *in each* of ``n_strips`` lateral strips
   (standard 80/40/20: 40 x 20 = 800 per segment, 64 000 in all, a pitch of
   0.76 mm x 10 mm; only the few thousand near the road are evaluated). An
   element is a radial tread spring (``tread_radial_stiffness_N_per_m3``
   times its footprint area) in series with the belt, and a brush bristle
   (``tread_shear_stiffness_N_per_m3`` times its area).

Road as the elements read it
----------------------------
Elements read the road averaged over their footprint, but never over less
than ``road_smoothing_length_m`` (5 mm) in either direction
(:meth:`Tyre.prepare_road`, exact for the bilinear road): road detail finer
than the element pitch is averaged, not aliased, and a sharp edge (cleat,
sett joint) becomes a face of about 5 mm whatever the resolution.

Normal contact
--------------
Elements are material points of the rotating rim. The base of an element is
``B = C + s z_w + (r0 - w) e_r + y e_y`` (``C`` wheel centre, ``e_r`` its
radial direction, ``y`` its strip offset along the spin axis ``e_y``). Its
compression is the vertical overlap of the tread with the road,
``u = max(h(B_x, B_y) - B_z, 0)``, with energy ``k_e u^2 / 2``. The exact
gradient of that energy is a force ``k_e u (-h_x, -h_y, 1)``: **along the
local road normal**, of magnitude ``k_e u / cos(alpha)`` on a face inclined by
``alpha`` (a radial spring whose tip slides on a frictionless incline). On a
slope the contact therefore follows the road normal: a wheel at rest gets a
force normal to the road and no spurious drive or brake torque, unlike a
contact point taken vertically below the wheel centre.

Per step the unknowns (belt DOFs of a window, ring offset) minimise the convex
energy ``1/2 x'(K + C/dt) x - (C/dt x_old)'x + G(s) + c_r/(2 dt) (s - s_old)^2
+ sum k_e u_e^2 / 2``. Newton's method uses the tangent planes of the road for
its steps and reads the road again at every iterate, with an Armijo line
search on the energy: the result is the equilibrium on the road itself (no
lag of one step, which near a kink of the road surface oscillates). Each
iteration is one dense solve of ``2 n_window + 1`` unknowns (banded plus the
ring's border row). Elements are culled first (:meth:`Tyre._cull`): a
segment, then a sub-segment x strip cell, is evaluated only if the road may
rise above its tread there (block maxima of the road,
:meth:`RoadSurface.height_upper_bound`); belt nodes beyond the evaluated
elements are unknowns for ``BELT_WINDOW_BENDING_LENGTHS`` bending lengths
``(4 EI / k_f)^(1/4)``, and relaxed (``w = 0``) further away.

Enveloping
----------
A short obstacle is swallowed by the belt bending over a few bending lengths
and by the ring mode lifting the whole belt, so the vertical force rises
smoothly over about the contact length instead of following the obstacle's
profile (tested against a single point follower on a 10 mm x 10 mm cleat).

Calibration of the ring law
---------------------------
A rigid-cross-section belt on springs stiffens as the contact patch grows
(load ~ deflection^1.5 for a circle on a spring bed), whereas a pneumatic
tyre, whose contact width grows too, is nearly linear. The ring mode absorbs
this: at construction the flat-road static load ``F_loc(delta)`` of belt and
tread alone (ring rigid) is computed for a table of local deflections,
averaged over rotation phases, and the ring law set to
``s(F) = F / k_v - delta_loc(F)``, piecewise linear. The static stiffness is
then ``k_v`` at every table load, at every resolution. It requires belt and
tread alone to be stiffer than ``k_v`` (checked; a clear error names the
parameters otherwise).

Tangential contact (brush)
--------------------------
Each element in contact carries a bristle deflection ``d`` (world frame, in
the road tangent plane). The belt is inextensible along the circumference:
its material moves along the deformed belt's tangent at
``omega_spin * effective_rolling_radius_m`` relative to the wheel centre; the
element base velocity is that plus the wheel-centre velocity and the rigid
rotation by the other angular-velocity components. The bristle tip sticks to
the road, ``d <- d - v_slip dt`` (tangential part), and the bristle force
``k_t d`` is limited to ``mu(x, y)`` times the element's normal force (Coulomb
sliding: the tip slides and ``d`` is scaled back). An element leaving contact
forgets its deflection. Pure slip on a flat road: small slip
``kappa = (omega_spin r_e - V) / V`` gives
``Fx = k_t'' b r0 r_e Theta^2 / 2 * kappa / (1 + kappa)`` (``b`` tread width,
``Theta`` the angle of the patch; the classic brush ``C_kappa = c_p L^2 / 2``
with ``c_p = k_t'' b``, ``L = r_e Theta``), large slip ``mu Fz``; laterally
alike with ``tan(alpha)``.

Rolling resistance is a moment about the spin axis,
``My_rr = -f_rr * Fz * r_loaded * tanh(omega_spin r_e / RR_FADE_SPEED_M_S)``:
a free-rolling wheel (zero axle torque) then carries ``Fx = -f_rr Fz`` through
the brush, as a real one does. The belt's foundation damping adds a
hysteresis that grows with speed (belt material passing through the
deflection): at 60 km/h and 4 kN it brings the free-rolling resistance from
``0.010 Fz`` to ``0.0115 Fz``.

Axes and signs of the output (:class:`TyreForces`)
--------------------------------------------------
Forces and moments are those the road exerts on the wheel, reduced to the
wheel centre ``C``. World: ``z`` up; road coordinates are world ``x, y``.
Wheel body: the spin axis is the body's local ``y`` axis (second column of
``wheel_rotation_matrix``), pointing to the left of the direction of travel;
a wheel rolling forwards spins positively about it; the body's local ``-z``
axis points at the material angle 0 of the belt. The road plane is the
least-squares plane of the road grid (:attr:`RoadSurface.mean_plane`, normal
``n_road``). Wheel-force-transducer (WFT) axes, non-rotating:
``y_w = e_y`` (spin axis, left); ``x_w = normalize(e_y x n_road)`` (forward,
along the wheel heading, in the road plane); ``z_w = x_w x y_w`` (up, in the
wheel plane; equals ``n_road`` without camber). ``Fx > 0`` drives the wheel
forwards, ``Fy > 0`` pushes it left, ``Fz > 0`` carries it. ``Mx, My, Mz``
are about ``x_w, y_w, z_w`` through ``C`` (right-handed): ``My < 0`` brakes a
forward-rolling wheel, ``Mz > 0`` turns it to the left. Road axes:
``x_r = x_w``, ``z_r = n_road``, ``y_r = z_r x x_r``. ``force_world_N`` and
``torque_world_N_m`` (about ``C``) are ready for pybullet:
``applyExternalForce(body, link, force_world_N, C, WORLD_FRAME)`` and
``applyExternalTorque(body, link, torque_world_N_m, WORLD_FRAME)``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers

import numpy as np

from roadtex.vehicle.road_surface import RoadSurface

__all__ = ["RESOLUTIONS", "Tyre", "TyreForces", "TyreParams"]

RESOLUTIONS = {
    "half": (40, 20, 10),
    "standard": (80, 40, 20),
    "double": (160, 80, 40),
}
"""``(n_segments, n_contact_elements, n_strips)`` of the thesis' FTire runs:
80 belt segments, 40 contact elements and 20 lateral strips as standard,
halved and doubled."""

BELT_WINDOW_BENDING_LENGTHS = 4.0
"""Belt segments solved beyond the element window, in bending lengths
``(4 EI / k_f)^(1/4)``: a belt deflection decays as ``exp(-x / length)``, so
clamping it to zero 4 lengths away changes it by under 2 %."""

RR_FADE_SPEED_M_S = 0.01
"""Rolling speed (m/s) below which the rolling-resistance moment fades to zero
(``tanh``), so a wheel at rest gets no moment and the sign change at zero speed
does not chatter; at 0.05 m/s it is 99.99 % established."""

CALIBRATION_LOAD_FACTOR = 2.0
"""The ring law is calibrated up to this multiple of ``rated_load_N``
(dynamic overloads on a rough road); beyond, it is extrapolated linearly."""

CALIBRATION_POINTS = 64
"""Loads in the calibration table (quadratically spaced in local deflection,
dense at small loads where the contact patch grows fastest)."""

CALIBRATION_MAX_FLOOR_FRACTION = 0.15
"""The static stiffness must be calibrated from at most this fraction of
``rated_load_N`` upwards (2 kN for the study's tyre, the bottom of the working
range); below, the first touch of the discrete contact elements is softer."""

CALIBRATION_PHASES = 4
"""Rotation phases, spread over one segment pitch, averaged in the
calibration (the flat-road load ripples slightly with the segment passing)."""

CULL_MARGIN_M = 1e-3
"""Belt and ring movement per step (m) the element culling allows for; a step
that moves the tread more is recomputed with conservative culling."""

ELEMENTS_PER_CULL_CELL = 8
"""Target number of elements along the circumference in one culling cell
(a segment is split into that many cells per strip, exactly dividing it)."""

MAX_NEWTON_ITERATIONS = 60
"""The normal-contact Newton method stops with an error after this many
iterations (it typically needs 1-3 per step)."""

NEWTON_STEP_TOL_M = 1e-7
"""The contact solution is converged when the next Newton step moves the belt
and ring by less than this (m): 0.1 um, i.e. about 0.1 N of load error."""

NEWTON_ROUNDING_STEP_M = 1e-6
"""A Newton step the energy cannot resolve any more (its terms of order
``c / dt * w^2`` round off) is accepted as converged if shorter than this (m)."""

LINE_SEARCH_MIN_STEP = 1e-6
"""Smallest line-search step fraction tried before giving up."""

MAX_DEFLECTION_FRACTION = 0.5
"""Overlaps of the undeformed tyre with the road beyond this fraction of the
unloaded radius are rejected: the model (radial belt deflection) is meaningless there."""

ROTATION_TOL = 1e-6
"""Tolerance on the orthonormality of the wheel rotation matrix."""


# ----------------------------------------------------------------------------- parameters


def _pos(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"tyre parameter {name} must be a finite number > 0, got {value!r}")


def _nonneg(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise ValueError(f"tyre parameter {name} must be a finite number >= 0, got {value!r}")


def _count(name, value, minimum):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"tyre parameter {name} must be an integer >= {minimum}, got {value!r}")


@dataclasses.dataclass(frozen=True)
class TyreParams:
    """Parameters of the tyre (SI units; the defaults describe an LT245/75R16
    Michelin LTX A/T2 at its working pressure and are estimates where stated).

    Attributes
    ----------
    unloaded_radius_m : float
        ``r0``: 30.47 in overall diameter / 2 = 0.387 m (maker's data).
    tread_width_m : float
        Width of the ground-contact tread, divided into the strips. The section
        width is 0.248 m (9.76 in); the tread is about 80 % of it (estimate).
    effective_rolling_radius_m : float
        ``r_e``, free-rolling radius: travel per revolution / 2 pi. About 670
        revolutions per mile for this size gives 0.382 m (estimate).
    vertical_stiffness_N_per_m : float
        Static vertical stiffness on a flat road, exact by calibration.
        4.0e5 N/m, the middle of the 3.5-4.7e5 N/m usually quoted for such a
        light-truck tyre (estimate; no measured value for this tyre).
    rated_load_N : float
        Maximum load, 3042 lb = 13530 N at 80 psi (sidewall); sets the
        calibration range (``CALIBRATION_LOAD_FACTOR`` times it).
    ring_damping_N_s_per_m : float
        Damper of the ring mode (belt to rim). In series with belt and tread it
        gives the wheel centre a low-frequency damping of about
        ``c (k_v / k_ring)^2``; with the ring tangent stiffness
        ``k_ring = 7e5 N/m`` at 4 kN, 1500 N s/m gives about 500 N s/m, the
        usual order for a tyre (estimate).
    belt_foundation_stiffness_N_per_m2 : float
        ``k_f``, radial support of the belt per metre of circumference.
        8e6 N/m^2 (estimate) makes belt and tread alone stiffer than ``k_v``
        at every load, as the calibration needs, and leaves them a little over
        half of the static deflection at 4 kN (the ring the rest): a contact
        length of about 0.10 m at 4 kN.
    belt_foundation_damping_N_s_per_m2 : float
        ``c_f``, radial damping of the belt per metre of circumference: with a
        belt and tread mass of about 3 kg/m, 600 N s/m^2 is 5 % of critical for
        the local belt mode (estimate; the belt itself is massless here).
    belt_bending_stiffness_N_m2 : float
        ``EI`` of the belt for radial bending: 5 N m^2, the order used in ring
        models of steel-belted tyres (estimate). With ``k_f`` it sets the
        bending length ``(4 EI / k_f)^(1/4)`` = 40 mm over which an obstacle is
        spread.
    tread_radial_stiffness_N_per_m3 : float
        Radial stiffness of the tread per unit footprint area: rubber modulus
        about 5 MPa x 70 % land ratio / 11 mm tread depth = 3e8 N/m^3 (estimate).
    tread_shear_stiffness_N_per_m3 : float
        Brush stiffness per unit area (tread shear plus the lumped tangential
        compliance of belt and carcass): 6e7 N/m^3 gives longitudinal and
        cornering stiffnesses of about 15 times the load at 4 kN (62 kN), the
        usual order for passenger-car and light-truck tyres (estimate).
    rolling_resistance_coefficient : float
        ``f_rr`` at low speed: 0.010, typical of light-truck all-terrain tyres
        (estimate). The belt damping adds a part growing with speed
        (+0.0015 at 60 km/h with the defaults).
    road_smoothing_length_m : float
        Shortest road detail the tread follows: the contact surface is the road
        averaged over the element footprint but at least over this length in
        both directions. 5 mm, about half the 11 mm tread depth (estimate):
        rubber of that thickness rounds sharper edges. It also keeps edges
        (cleats, sett joints) resolution-independent: their faces tilt the
        contact force over this length whatever the element pitch.
    n_segments, n_contact_elements, n_strips : int
        Resolution (see :data:`RESOLUTIONS`): belt segments around the
        circumference; contact elements along the circumference per belt
        segment *in each* lateral strip; lateral strips across the tread.
    """

    unloaded_radius_m: float = 0.387
    tread_width_m: float = 0.20
    effective_rolling_radius_m: float = 0.382
    vertical_stiffness_N_per_m: float = 4.0e5
    rated_load_N: float = 13530.0
    ring_damping_N_s_per_m: float = 1500.0
    belt_foundation_stiffness_N_per_m2: float = 8.0e6
    belt_foundation_damping_N_s_per_m2: float = 600.0
    belt_bending_stiffness_N_m2: float = 5.0
    tread_radial_stiffness_N_per_m3: float = 3.0e8
    tread_shear_stiffness_N_per_m3: float = 6.0e7
    rolling_resistance_coefficient: float = 0.010
    road_smoothing_length_m: float = 0.005
    n_segments: int = 80
    n_contact_elements: int = 40
    n_strips: int = 20

    _POSITIVE = (
        "unloaded_radius_m", "tread_width_m", "effective_rolling_radius_m", "vertical_stiffness_N_per_m",
        "rated_load_N", "belt_foundation_stiffness_N_per_m2", "belt_bending_stiffness_N_m2",
        "tread_radial_stiffness_N_per_m3", "tread_shear_stiffness_N_per_m3", "road_smoothing_length_m",
    )
    _NON_NEGATIVE = (
        "ring_damping_N_s_per_m", "belt_foundation_damping_N_s_per_m2", "rolling_resistance_coefficient",
    )

    def __post_init__(self):
        for name in self._POSITIVE:
            _pos(name, getattr(self, name))
        for name in self._NON_NEGATIVE:
            _nonneg(name, getattr(self, name))
        _count("n_segments", self.n_segments, 8)
        _count("n_strips", self.n_strips, 1)
        _count("n_contact_elements", self.n_contact_elements, 1)
        if not 0.5 * self.unloaded_radius_m < self.effective_rolling_radius_m <= self.unloaded_radius_m:
            raise ValueError(
                f"tyre parameter effective_rolling_radius_m={self.effective_rolling_radius_m} must lie in "
                f"(0.5, 1] x unloaded_radius_m={self.unloaded_radius_m}"
            )
        if self.tread_width_m > self.unloaded_radius_m:
            raise ValueError(f"tyre parameter tread_width_m={self.tread_width_m} exceeds the radius; check units")
        if self.rolling_resistance_coefficient >= 1:
            raise ValueError(
                f"tyre parameter rolling_resistance_coefficient={self.rolling_resistance_coefficient} must be < 1")

    @classmethod
    def from_config(cls, config: dict) -> TyreParams:
        """Parameters from a configuration mapping; missing keys take the defaults.

        ``resolution`` (``"half"``, ``"standard"``, ``"double"``) may replace
        the three resolution counts.

        Raises
        ------
        ValueError
            Naming the unknown key, the key with a bad value, or a conflict.
        """
        if not isinstance(config, dict):
            raise ValueError(f"tyre configuration must be a mapping, got {type(config).__name__}")
        fields = {f.name for f in dataclasses.fields(cls)}
        values = dict(config)
        if "resolution" in values:
            name = values.pop("resolution")
            if name not in RESOLUTIONS:
                raise ValueError(f"tyre parameter resolution must be one of {sorted(RESOLUTIONS)}, got {name!r}")
            clash = [k for k in ("n_segments", "n_contact_elements", "n_strips") if k in values]
            if clash:
                raise ValueError(f"tyre parameter {clash[0]} conflicts with resolution={name!r}: give one or the other")
            values.update(zip(("n_segments", "n_contact_elements", "n_strips"), RESOLUTIONS[name]))
        for key in values:
            if key not in fields:
                raise ValueError(f"unknown tyre parameter {key!r}; expected one of {sorted(fields)} or 'resolution'")
        return cls(**values)

    def with_resolution(self, name: str) -> TyreParams:
        """The same tyre at resolution ``"half"``, ``"standard"`` or ``"double"``."""
        if name not in RESOLUTIONS:
            raise ValueError(f"resolution must be one of {sorted(RESOLUTIONS)}, got {name!r}")
        n_seg, n_ce, n_st = RESOLUTIONS[name]
        return dataclasses.replace(self, n_segments=n_seg, n_contact_elements=n_ce, n_strips=n_st)


# ----------------------------------------------------------------------------- discretisation


def _hermite(t: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite beam shape functions at ``t`` in [0, 1] of an element of ``length``:
    weights of ``(w_i, theta_i, w_i+1, theta_i+1)`` (``theta = dw/ds``) for the deflection,
    and for its derivative ``dw/ds``."""
    t = np.asarray(t, dtype=np.float64)
    t2, t3 = t * t, t * t * t
    n = np.stack([1 - 3 * t2 + 2 * t3, length * (t - 2 * t2 + t3), 3 * t2 - 2 * t3, length * (t3 - t2)], axis=-1)
    dn = np.stack([(6 * t2 - 6 * t) / length, 1 - 4 * t + 3 * t2, (6 * t - 6 * t2) / length, 3 * t2 - 2 * t],
                  axis=-1)
    return n, dn


class _Structure:
    """Derived discretisation of a tyre (shared by the model and its calibration)."""

    def __init__(self, p: TyreParams):
        self.p = p
        self.r0 = p.unloaded_radius_m
        self.n_seg = p.n_segments
        self.per_strip = p.n_contact_elements  # elements per strip per segment
        self.n_strips = p.n_strips
        self.dphi = 2.0 * math.pi / self.n_seg
        self.ds = self.r0 * self.dphi  # segment pitch on the unloaded circumference
        self.pitch = self.ds / self.per_strip  # element pitch along the circumference
        self.strip_width = p.tread_width_m / p.n_strips
        self.area = self.pitch * self.strip_width
        self.k_normal = p.tread_radial_stiffness_N_per_m3 * self.area
        self.k_shear = p.tread_shear_stiffness_N_per_m3 * self.area
        # Position of each element of a segment between its two nodes (0..1), and the
        # Hermite weights of (w, dw/ds) at both nodes for its deflection and slope.
        self.lam = (np.arange(self.per_strip) + 0.5) / self.per_strip
        self.basis, self.dbasis = _hermite(self.lam, self.ds)
        self.basis_outer = self.basis[:, :, None] * self.basis[:, None, :]
        self.y = (np.arange(p.n_strips) + 0.5) * self.strip_width - 0.5 * p.tread_width_m
        self.y_edges = np.arange(p.n_strips + 1) * self.strip_width - 0.5 * p.tread_width_m
        # Body-frame angles of segment nodes and of element rows (phi = 0 points down, +x forwards).
        phi_row = ((np.arange(self.n_seg)[:, None] + self.lam[None, :]) * self.dphi).ravel()
        self.sin_row, self.cos_row = np.sin(phi_row), np.cos(phi_row)
        # Largest gap between a segment's tread arc and its chord, and the largest
        # axis-aligned extent of a segment-strip cell at any heading (coarse culling).
        self.cull_cells = max(q for q in range(1, self.per_strip + 1)
                              if self.per_strip % q == 0 and self.per_strip // q >= ELEMENTS_PER_CULL_CELL
                              or q == 1)
        self.sagitta = self.r0 * (1.0 - math.cos(0.5 * self.dphi))
        self.sub_sagitta = self.r0 * (1.0 - math.cos(0.5 * self.dphi / self.cull_cells))
        self.segment_box = self.ds + p.tread_width_m + 2.0 * (self.sagitta + CULL_MARGIN_M)
        self.cell_box = self.ds / self.cull_cells + self.strip_width + 2.0 * (self.sub_sagitta + CULL_MARGIN_M)
        self.bending_length = (4.0 * p.belt_bending_stiffness_N_m2 / p.belt_foundation_stiffness_N_per_m2) ** 0.25
        self.n_bend = math.ceil(BELT_WINDOW_BENDING_LENGTHS * self.bending_length / self.ds) + 1
        self._kb_cache: dict[int, np.ndarray] = {}

    def belt_matrices(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness (foundation + bending) and damping matrices of ``n`` consecutive
        belt nodes, DOFs ``(w_0, theta_0, w_1, theta_1, ...)``, clamped
        (``w = theta = 0``) at the nodes just beyond both ends.

        Euler-Bernoulli beam elements of one segment pitch on a Winkler
        foundation, consistent (cubic Hermite) matrices.
        """
        if n not in self._kb_cache:
            h, p = self.ds, self.p
            bend = p.belt_bending_stiffness_N_m2 / h ** 3 * np.array(
                [[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                 [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
            found = h / 420.0 * np.array(
                [[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                 [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
            size = 2 * (n + 2)  # with one clamped ghost node at each end
            k = np.zeros((size, size))
            cmat = np.zeros((size, size))
            for e in range(n + 1):
                sl = slice(2 * e, 2 * e + 4)
                k[sl, sl] += bend + p.belt_foundation_stiffness_N_per_m2 * found
                cmat[sl, sl] += p.belt_foundation_damping_N_s_per_m2 * found
            self._kb_cache[n] = (k[2:-2, 2:-2].copy(), cmat[2:-2, 2:-2].copy())
        return self._kb_cache[n]


class _RingLaw:
    """Piecewise-linear ring spring ``g(s)`` through ``(s_k, F_k)``, ``s_0 = F_0 = 0``,
    extended linearly below 0 and beyond the last point."""

    def __init__(self, s_nodes: np.ndarray, f_nodes: np.ndarray):
        self.s = np.asarray(s_nodes, dtype=np.float64)
        self.f = np.asarray(f_nodes, dtype=np.float64)
        self.k = np.diff(self.f) / np.diff(self.s)
        self.e = np.concatenate([[0.0], np.cumsum(0.5 * (self.f[:-1] + self.f[1:]) * np.diff(self.s))])
        self.last = self.s.size - 1

    def segment(self, s: float) -> int:
        if s < 0.0:
            return -1
        return min(int(np.searchsorted(self.s, s, side="right")) - 1, self.last)

    def _piece(self, s):
        j = self.segment(s)
        if j < 0:
            return 0.0, 0.0, 0.0, self.k[0], s
        return self.s[j], self.f[j], self.e[j], self.k[min(j, self.last - 1)], s - self.s[j]

    def force(self, s: float) -> float:
        _, f0, _, k, ds = self._piece(s)
        return f0 + k * ds

    def stiffness(self, s: float) -> float:
        return self._piece(s)[3]

    def energy(self, s: float) -> float:
        _, f0, e0, k, ds = self._piece(s)
        return e0 + f0 * ds + 0.5 * k * ds * ds

    def deflection(self, force: float) -> float:
        """Inverse of :meth:`force` (for reporting and initial guesses)."""
        if force <= 0:
            return force / self.k[0]
        if force >= self.f[-1]:
            return self.s[-1] + (force - self.f[-1]) / self.k[-1]
        return float(np.interp(force, self.f, self.s))


def _group_deflection(x: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """Deflection (or slope, with the derivative basis) at every (segment, sub-position)
    of a window with DOFs ``x = (w_0, theta_0, w_1, ...)``: shape (n - 1, m)."""
    quad = np.lib.stride_tricks.sliding_window_view(x, 4)[::2]  # (w, theta) of nodes a, a+1
    return quad @ basis.T


def _scatter_quads(values: np.ndarray, size: int) -> np.ndarray:
    """Add per-segment contributions (shape (n - 1, 4)) to the DOFs 2a .. 2a + 3."""
    out = np.zeros(size)
    for j in range(4):
        out[j:j + 2 * values.shape[0]:2] += values[:, j]
    return out


# Element-sized products are written as elementwise sums, never np.dot or @: OpenBLAS may
# thread a long dot product, which costs milliseconds on a busy machine.


def _solve_normal(sample, group, basis, basis_outer, k, a_mat, rhs_w, x0, ring: _RingLaw | None, s0, s_old,
                  c_ring_dt):
    """Minimise the convex contact energy over the belt DOFs ``x`` (and ring offset ``s``).

    ``sample(x, s) -> (u, c, cs, extra)`` gives the elements' penetrations at
    that state, read on the road itself, and their losses per unit element
    deflection (``c``) and ring offset (``cs``), i.e. the tangent planes of the
    road. Energy: ``1/2 x'A x - rhs_w'x + G(s) + c_ring_dt/2 (s - s_old)^2
    + sum k/2 max(u, 0)^2``. Newton's method on the tangent planes, with an
    Armijo line search on the energy evaluated on the road, so the solution
    is the equilibrium on the road as it is (no lag of one step behind the
    deformation, which near a kink of the road surface would oscillate).
    Element terms are summed per (segment, sub-position) group first: the
    group's weights on the four DOFs of its segment are shared.

    Returns ``x, s, u, f, extra`` of the solution.
    """
    n = a_mat.shape[0]  # DOFs
    m = basis.shape[0]
    n_quads = n // 2 - 1  # segments of the window
    n_groups = n_quads * m
    offsets = 2 * np.arange(n_quads)
    x = np.array(x0, dtype=np.float64)
    s = float(s0) if ring is not None else 0.0

    def energy(x_, s_, u_):
        up = np.maximum(u_, 0.0)
        e = 0.5 * x_ @ (a_mat @ x_) - rhs_w @ x_ + 0.5 * k * float((up * up).sum())
        if ring is not None:
            e += ring.energy(s_) + 0.5 * c_ring_dt * (s_ - s_old) ** 2
        return e

    u, c, cs, extra = sample(x, s)
    e = energy(x, s, u)
    for _ in range(MAX_NEWTON_ITERATIONS):
        act = u > 0.0
        f = np.where(act, k * u, 0.0)
        kc = np.where(act, k * c, 0.0)
        sum_cf = np.bincount(group, c * f, n_groups).reshape(n_quads, m)
        sum_kcc = np.bincount(group, kc * c, n_groups).reshape(n_quads, m)
        gw = a_mat @ x - rhs_w - _scatter_quads(sum_cf @ basis, n)
        h = a_mat.copy()
        h_quads = np.einsum("ak,kij->aij", sum_kcc, basis_outer)
        for i in range(4):
            for j in range(4):
                h[offsets + i, offsets + j] += h_quads[:, i, j]
        if ring is not None:
            gs = ring.force(s) + c_ring_dt * (s - s_old) - float((cs * f).sum())
            sum_kccs = np.bincount(group, kc * cs, n_groups).reshape(n_quads, m)
            border = _scatter_quads(sum_kccs @ basis, n)
            hss = ring.stiffness(s) + c_ring_dt + float((np.where(act, k * cs * cs, 0.0)).sum())
            full = np.empty((n + 1, n + 1))
            full[:n, :n] = h
            full[:n, n] = border
            full[n, :n] = border
            full[n, n] = hss
            step = np.linalg.solve(full, -np.concatenate([gw, [gs]]))
            dx, dsr = step[:n], float(step[n])
            slope = float(gw @ dx + gs * dsr)
        else:
            dx, dsr = np.linalg.solve(h, -gw), 0.0
            slope = float(gw @ dx)
        size = max(float(np.abs(dx[0::2]).max()), abs(dsr))
        if slope >= 0.0 or size < NEWTON_STEP_TOL_M:
            return x, s, u, f, extra  # at the minimum to rounding
        alpha = 1.0
        while True:
            x_t, s_t = x + alpha * dx, s + alpha * dsr
            u_t, c_t, cs_t, extra_t = sample(x_t, s_t)
            e_t = energy(x_t, s_t, u_t)
            if e_t <= e + 1e-4 * alpha * slope:
                break
            alpha *= 0.5
            if alpha < LINE_SEARCH_MIN_STEP:
                if size < NEWTON_ROUNDING_STEP_M:
                    return x, s, u, f, extra  # the energy no longer resolves the step: converged
                raise RuntimeError(
                    "tyre normal contact: the line search failed (the contact energy does not decrease "
                    "along the Newton step); this indicates an ill-posed road or tyre state")
        x, s, u, c, cs, extra, e = x_t, s_t, u_t, c_t, cs_t, extra_t, e_t
    raise RuntimeError(
        f"tyre normal contact did not converge in {MAX_NEWTON_ITERATIONS} Newton iterations "
        f"({int((u > 0).sum())} elements in contact); this indicates an ill-posed road or tyre state"
    )


@functools.lru_cache(maxsize=64)
def _ring_law(p: TyreParams) -> _RingLaw:
    """Calibrate the ring spring so the flat-road static stiffness equals ``k_v`` (module docstring)."""
    st = _Structure(p)
    r0, k_v = st.r0, p.vertical_stiffness_N_per_m
    f_max = CALIBRATION_LOAD_FACTOR * p.rated_load_N
    # The layers without the ring must be stiffer than k_v, so this deflection carries at least f_max.
    delta_max = f_max / k_v
    if delta_max > MAX_DEFLECTION_FRACTION * r0:
        raise ValueError(
            f"vertical_stiffness_N_per_m={k_v} is too soft for rated_load_N={p.rated_load_N}: the calibration "
            f"deflection {delta_max:.3f} m exceeds {MAX_DEFLECTION_FRACTION} x unloaded_radius_m"
        )
    deltas = delta_max * (np.arange(1, CALIBRATION_POINTS + 1) / CALIBRATION_POINTS) ** 2
    loads = np.zeros_like(deltas)
    k_row = st.k_normal * st.n_strips  # on a flat road every strip of a row is loaded alike
    for phase in (np.arange(CALIBRATION_PHASES) / CALIBRATION_PHASES) * st.dphi:
        for j, delta in enumerate(deltas):
            theta_max = math.acos(1.0 - delta / r0)
            i0 = math.floor((-theta_max - phase) / st.dphi) - 1
            i1 = math.ceil((theta_max - phase) / st.dphi) + 1
            seg = np.arange(i0, i1)
            theta = ((seg[:, None] + st.lam[None, :]) * st.dphi + phase).ravel()
            node = np.repeat(seg - i0 + st.n_bend, st.per_strip)
            n = (i1 - i0) + 1 + 2 * st.n_bend
            cos_t = np.cos(theta)
            group = node * st.per_strip + np.tile(np.arange(st.per_strip), seg.size)
            u_free = r0 * cos_t - (r0 - delta)  # flat road: penetration is linear in the deflection
            zeros = np.zeros_like(cos_t)

            def sample(x, s, u_free=u_free, cos_t=cos_t, zeros=zeros, group=group):
                return u_free - cos_t * _group_deflection(x, st.basis).ravel()[group], cos_t, zeros, None

            _, _, _, f, _ = _solve_normal(sample, group, st.basis, st.basis_outer, k_row, st.belt_matrices(n)[0],
                                          np.zeros(2 * n), np.zeros(2 * n), None, 0.0, 0.0, 0.0)
            loads[j] += float(f.sum()) / CALIBRATION_PHASES  # flat road: element forces are vertical
    s_nodes = loads / k_v - deltas
    # Below the first load from which s rises steadily, the first touch of the discrete
    # elements dominates (they sit slightly inside the unloaded circle's lowest point);
    # the ring law is linear from zero to that load.
    ok = np.concatenate([s_nodes[:-1] < s_nodes[1:], [True]]) & (s_nodes > 0)
    bad = np.flatnonzero(~ok)
    first = int(bad[-1]) + 1 if bad.size else 0
    if first >= s_nodes.size or loads[first] > CALIBRATION_MAX_FLOOR_FRACTION * p.rated_load_N:
        j = min(first, s_nodes.size - 1)
        raise ValueError(
            "the belt and tread layers alone are softer than vertical_stiffness_N_per_m="
            f"{k_v:g} up to {loads[j]:.0f} N (they carry {loads[j]:.0f} N at {deltas[j] * 1e3:.2f} mm), so no "
            "ring spring gives that static stiffness over the working loads: raise "
            "belt_foundation_stiffness_N_per_m2, belt_bending_stiffness_N_m2 or tread_radial_stiffness_N_per_m3"
        )
    law = _RingLaw(np.concatenate([[0.0], s_nodes[first:]]), np.concatenate([[0.0], loads[first:]]))
    law.calibrated_from_N = float(loads[first])
    return law


# ----------------------------------------------------------------------------- results


@dataclasses.dataclass(frozen=True)
class TyreForces:
    """Road-on-wheel forces of one step, at the wheel centre (axes: module docstring).

    Attributes
    ----------
    fx_N, fy_N, fz_N, mx_N_m, my_N_m, mz_N_m : float
        Components in wheel-force-transducer axes.
    force_world_N, torque_world_N_m : ndarray (3,)
        The same force and moment (about the wheel centre) in world axes.
    force_road_N : ndarray (3,)
        The force in road axes (``z`` along the road-plane normal).
    wft_axes, road_axes : ndarray (3, 3)
        Unit axes as columns, in world coordinates.
    in_contact : bool
        False when no element touches the road (all forces are then zero).
    n_contact_elements, n_sliding_elements : int
        Elements in contact, and those of them sliding.
    contact_length_m : float
        Extent of the elements in contact along ``x_w`` plus one element pitch.
    contact_point_m : ndarray (3,)
        Normal-force-weighted mean contact point (world); NaN without contact.
    loaded_radius_m : float
        Distance from the wheel centre to that point along ``z_w``; NaN without contact.
    ring_deflection_m, max_belt_deflection_m : float
        Ring offset ``s`` and the largest belt deflection ``w``.
    road_lookups : int
        Road height-and-slope point lookups made in this step (every element
        evaluated is looked up once per Newton iterate, plus one probe).
    elements_evaluated : int
        Contact elements kept by the culling (see :meth:`Tyre._cull`).
    """

    fx_N: float
    fy_N: float
    fz_N: float
    mx_N_m: float
    my_N_m: float
    mz_N_m: float
    force_world_N: np.ndarray
    torque_world_N_m: np.ndarray
    force_road_N: np.ndarray
    wft_axes: np.ndarray
    road_axes: np.ndarray
    in_contact: bool
    n_contact_elements: int
    n_sliding_elements: int
    contact_length_m: float
    contact_point_m: np.ndarray
    loaded_radius_m: float
    ring_deflection_m: float
    max_belt_deflection_m: float
    road_lookups: int
    elements_evaluated: int

    @property
    def wft(self) -> np.ndarray:
        """``[Fx, Fy, Fz, Mx, My, Mz]`` in WFT axes (N, N m)."""
        return np.array([self.fx_N, self.fy_N, self.fz_N, self.mx_N_m, self.my_N_m, self.mz_N_m])


# ----------------------------------------------------------------------------- model


def _vector(name, value, shape=(3,)):
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _block_size(base: float, extents: np.ndarray) -> float:
    """Block size for :meth:`RoadSurface.height_upper_bound`: ``base`` doubled until it
    holds every box, so the road builds block maxima for very few sizes."""
    size = base
    largest = float(np.max(extents)) if extents.size else 0.0
    while size < largest:
        size *= 2.0
    return size


def _unit(v):
    return v / np.linalg.norm(v)


def _dot(a, b):
    """Row-wise dot product of (n, 3) arrays."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _cross(a, b):
    """Cross product of (3,) or (n, 3) arrays (np.cross is slow on small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


class Tyre:
    """The flexible-belt brush tyre (see the module docstring for the model).

    The state (belt deflections, ring offset, bristle deflections) persists
    between calls of :meth:`step`; :meth:`reset` clears it.

    Parameters
    ----------
    params : TyreParams, optional
        Defaults to the study's tyre at standard resolution.
    """

    def __init__(self, params: TyreParams | None = None):
        self.params = params if params is not None else TyreParams()
        self._st = _Structure(self.params)
        self.ring_law = _ring_law(self.params)
        st = self._st
        self.footprint_m = (st.pitch, st.strip_width)
        self.n_elements = self.params.n_segments * self.params.n_contact_elements * self.params.n_strips
        ell = self.params.road_smoothing_length_m
        self.contact_box_m = (max(st.pitch, ell), max(st.strip_width, ell))
        self._road_cache: tuple[RoadSurface, RoadSurface] | None = None
        self.reset()

    # ------------------------------------------------------------------ state

    def reset(self) -> None:
        """Relax the tyre: no belt deflection, no ring offset, no bristle deflection."""
        st = self._st
        self._w = np.zeros(st.n_seg)
        self._theta = np.zeros(st.n_seg)
        self._s = 0.0
        self._phi_foot: float | None = None  # material angle under the wheel at the last step
        self._d = np.zeros((st.n_seg * st.per_strip, st.n_strips, 3))
        self._d_live = (np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp))

    def get_state(self) -> dict:
        """A copy of the internal state (for checkpoints of a simulation)."""
        return {"w_m": self._w.copy(), "slope": self._theta.copy(), "s_m": self._s, "bristle_m": self._d.copy(),
                "phi_foot": self._phi_foot}

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`."""
        w = np.asarray(state["w_m"], dtype=np.float64)
        theta = np.asarray(state["slope"], dtype=np.float64)
        d = np.asarray(state["bristle_m"], dtype=np.float64)
        if w.shape != self._w.shape or theta.shape != self._w.shape or d.shape != self._d.shape:
            raise ValueError("tyre state does not match this tyre's resolution")
        self._w, self._theta, self._s, self._d = w.copy(), theta.copy(), float(state["s_m"]), d.copy()
        self._phi_foot = state.get("phi_foot")
        self._d_live = tuple(np.nonzero(np.any(self._d != 0.0, axis=-1)))

    # ------------------------------------------------------------------ road

    def prepare_road(self, road: RoadSurface) -> RoadSurface:
        """The road as this tyre's elements read it (cached for the last road given).

        Heights are averaged over :attr:`contact_box_m`: the element footprint
        (circumferential pitch x strip width), but never less than
        ``road_smoothing_length_m`` (see :meth:`RoadSurface.box_averaged`).
        Element heights and normals both come from this surface. :meth:`step`
        calls this itself; calling it once up front only moves the one-time
        averaging cost out of the first step.
        """
        if not isinstance(road, RoadSurface):
            raise TypeError(f"road must be a RoadSurface, got {type(road).__name__}")
        if road.averaging_box_m is not None and np.allclose(road.averaging_box_m, self.contact_box_m, rtol=1e-9):
            return road
        if self._road_cache is None or self._road_cache[0] is not road:
            self._road_cache = (road, road.box_averaged(*self.contact_box_m))
        return self._road_cache[1]

    # ------------------------------------------------------------------ stepping

    def step(self, dt, wheel_position_m, wheel_rotation_matrix, wheel_velocity_m_s,
             wheel_angular_velocity_rad_s, road: RoadSurface) -> TyreForces:
        """Advance the tyre by ``dt`` seconds and return the contact forces.

        Parameters
        ----------
        dt : float
            Time step, s (> 0).
        wheel_position_m : array (3,)
            Wheel centre, world.
        wheel_rotation_matrix : array (3, 3)
            Wheel body orientation (body to world); its second column is the spin axis.
        wheel_velocity_m_s, wheel_angular_velocity_rad_s : array (3,)
            Wheel centre velocity and wheel angular velocity (spin included), world.
        road : RoadSurface
            The road (averaged over the element footprint on first use, see :meth:`prepare_road`).

        Raises
        ------
        ValueError
            On non-finite or malformed inputs, or a wheel sunk beyond the model's range.
        """
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) or dt <= 0:
            raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
        v = _vector("wheel_velocity_m_s", wheel_velocity_m_s)
        omega = _vector("wheel_angular_velocity_rad_s", wheel_angular_velocity_rad_s)
        return self._evaluate(float(dt), wheel_position_m, wheel_rotation_matrix, v, omega, road)

    def solve_static(self, wheel_position_m, wheel_rotation_matrix, road: RoadSurface) -> TyreForces:
        """Static equilibrium of the tyre at a fixed wheel pose: no damping, no
        sliding velocity; bristle deflections are kept, limited by friction."""
        zero = np.zeros(3)
        return self._evaluate(None, wheel_position_m, wheel_rotation_matrix, zero, zero, road)

    def _evaluate(self, dt, position, rotation, v, omega, road, conservative=False) -> TyreForces:
        st, p = self._st, self.params
        c = _vector("wheel_position_m", position)
        rot = _vector("wheel_rotation_matrix", rotation, (3, 3))
        if np.abs(rot.T @ rot - np.eye(3)).max() > ROTATION_TOL or np.linalg.det(rot) <= 0:
            raise ValueError("wheel_rotation_matrix must be a proper rotation (orthonormal, det +1)")
        road_h = self.prepare_road(road)
        queries0 = road_h.queries
        r0, n_seg, m = st.r0, st.n_seg, st.per_strip

        # Axes: spin axis, road plane, wheel-force-transducer frame.
        e_y = rot[:, 1]
        n_road = road_h.mean_normal
        x_w = np.cross(e_y, n_road)
        if np.linalg.norm(x_w) < 1e-6:
            raise ValueError("the wheel's spin axis is normal to the road (wheel lying flat)")
        x_w = _unit(x_w)
        z_w = np.cross(x_w, e_y)
        wft_axes = np.column_stack([x_w, e_y, z_w])
        road_axes = np.column_stack([x_w, np.cross(n_road, x_w), n_road])
        spin = float(omega @ e_y)

        # Sanity of the pose: the undeformed overlap at the wheel plane's lowest point.
        probe = c - r0 * z_w
        h_probe = float(road_h.height(probe[0], probe[1]))
        overlap = r0 - float((c - np.array([probe[0], probe[1], h_probe])) @ n_road) / float(z_w @ n_road)
        if overlap > MAX_DEFLECTION_FRACTION * r0:
            raise ValueError(
                f"the undeformed tyre overlaps the road by {overlap:.3f} m, beyond "
                f"{MAX_DEFLECTION_FRACTION} x unloaded_radius_m: wheel centre below the model's range"
            )

        down_body = rot.T @ (-z_w)
        phi_foot = math.atan2(down_body[0], -down_body[2])
        i_c = round(phi_foot / st.dphi)
        # The deflection pattern stays under the wheel while the belt material turns through
        # it: the previous field carried along by the rotation since then predicts this one.
        w_pred, theta_pred = self._advected(phi_foot)
        seg_g, sub, strip = self._cull(c, rot, z_w, e_y, road_h, i_c, w_pred, theta_pred, conservative)
        n_eval = int(seg_g.size)
        s_old = self._s
        if seg_g.size == 0:
            w_rel, theta_rel, s_rel = self._relaxed(dt)
            if not conservative and self._moved(w_pred, theta_pred, w_rel, theta_rel, s_rel):
                return self._redo(road_h.queries - queries0, dt, position, rotation, v, omega, road)
            self._w, self._theta, self._s, self._phi_foot = w_rel, theta_rel, s_rel, phi_foot
            self._forget_bristles()
            return self._no_contact(wft_axes, road_axes, road_h.queries - queries0, n_eval)

        # Elements of the live cells, and the belt window around them.
        first = int(seg_g.min()) - st.n_bend
        n_nodes = int(seg_g.max()) + 2 + st.n_bend - first
        if n_nodes > n_seg:
            raise ValueError(f"the belt window ({n_nodes} segments) exceeds the belt ({n_seg}); check the wheel pose")
        nodes_global = np.arange(first, first + n_nodes) % n_seg
        node = seg_g - first
        row = (seg_g % n_seg) * m + sub
        x_old = np.column_stack([self._w[nodes_global], self._theta[nodes_global]]).ravel()  # material
        x_pred = np.column_stack([w_pred[nodes_global], theta_pred[nodes_global]]).ravel()

        sin_p, cos_p = st.sin_row[row], st.cos_row[row]
        erx = sin_p * rot[0, 0] - cos_p * rot[0, 2]
        ery = sin_p * rot[1, 0] - cos_p * rot[1, 2]
        erz = sin_p * rot[2, 0] - cos_p * rot[2, 2]
        y_el = st.y[strip]
        group = node * m + sub
        lat = (c[0] + y_el * e_y[0], c[1] + y_el * e_y[1], c[2] + y_el * e_y[2])

        def sample(x, s):
            """Element bases at belt DOFs x and ring offset s, their compression (the
            vertical overlap of the tread with the road, continuous on the bilinear
            road) and its losses per unit belt deflection and ring offset."""
            rad = r0 - _group_deflection(x, st.basis).ravel()[group]
            bx = lat[0] + s * z_w[0] + rad * erx
            by = lat[1] + s * z_w[1] + rad * ery
            bz = lat[2] + s * z_w[2] + rad * erz
            h, hx, hy = road_h.height_and_slope(bx, by)
            c_w = hx * erx + hy * ery - erz  # -du/dw: the tip moves along -e_r
            c_s = z_w[2] - hx * z_w[0] - hy * z_w[1]  # -du/ds: the tip moves along z_w
            return h - bz, c_w, c_s, (hx, hy, bx, by, bz, rad)

        a_mat, c_mat = st.belt_matrices(n_nodes)
        if dt is None:
            c_r_dt, rhs = 0.0, np.zeros(2 * n_nodes)
        else:
            c_r_dt = p.ring_damping_N_s_per_m / dt
            rhs = (c_mat / dt) @ x_old
            a_mat = a_mat + c_mat / dt
        x_win, s_new, u, f, geo = _solve_normal(sample, group, st.basis, st.basis_outer, st.k_normal, a_mat, rhs,
                                                x_pred, self.ring_law, s_old, s_old, c_r_dt)
        hx, hy, bx, by, bz, rad = geo
        w_new = np.zeros(n_seg)  # the solved window; relaxed elsewhere
        theta_new = np.zeros(n_seg)
        w_new[nodes_global] = x_win[0::2]
        theta_new[nodes_global] = x_win[1::2]
        if not conservative and self._moved(w_pred, theta_pred, w_new, theta_new, s_new):
            # The culling assumed the belt moves less than CULL_MARGIN_M: redo without that assumption.
            return self._redo(road_h.queries - queries0, dt, position, rotation, v, omega, road)
        self._w, self._theta, self._s, self._phi_foot = w_new, theta_new, s_new, phi_foot
        ic = np.flatnonzero(f > 0.0)
        d_old = self._d[row[ic], strip[ic]]  # a copy
        self._forget_bristles()
        if ic.size == 0:
            return self._no_contact(wft_axes, road_axes, road_h.queries - queries0, n_eval)

        # Bases and contact points of the elements in contact. The road pushes along its
        # normal; a tread spring compressed by u over a face inclined by alpha gets
        # k u / cos(alpha) from it (the energy k u^2 / 2 gives exactly that force).
        slope_norm = np.sqrt(1.0 + hx[ic] ** 2 + hy[ic] ** 2)
        fn = f[ic] * slope_norm
        un = u[ic] / slope_norm  # distance of the base below the road's tangent plane
        n_c = np.column_stack([-hx[ic], -hy[ic], np.ones(ic.size)]) / slope_norm[:, None]
        e_r = np.column_stack([erx[ic], ery[ic], erz[ic]])
        b_c = np.column_stack([bx[ic], by[ic], bz[ic]])
        rad_new = rad[ic]
        group_ic = group[ic]
        q_c = b_c + un[:, None] * n_c

        # Brush: bristle deflection from the slip velocity of the element base.
        d = d_old - _dot(d_old, n_c)[:, None] * n_c
        if dt is not None:
            # Inextensible belt: its material moves along the deformed belt's tangent at
            # omega_spin * r_e (backwards at the bottom for forward rolling).
            dw_dphi = _group_deflection(x_win, st.dbasis).ravel()[group_ic] * r0
            belt_dir = dw_dphi[:, None] * e_r + rad_new[:, None] * _cross(e_y, e_r)
            belt_dir /= np.sqrt(_dot(belt_dir, belt_dir))[:, None]
            omega_other = omega - spin * e_y
            v_base = v + _cross(omega_other, b_c - c) + (spin * p.effective_rolling_radius_m) * belt_dir
            d -= (v_base - _dot(v_base, n_c)[:, None] * n_c) * dt
        mu = road_h.mu(q_c[:, 0], q_c[:, 1])
        limit = mu * fn / st.k_shear
        mag = np.sqrt(_dot(d, d))
        sliding = mag > limit
        if sliding.any():
            d[sliding] *= (limit[sliding] / mag[sliding])[:, None]
        self._d[row[ic], strip[ic]] = d
        self._d_live = (row[ic], strip[ic])

        f_el = fn[:, None] * n_c + st.k_shear * d
        force = f_el.sum(axis=0)
        torque = _cross(q_c - c, f_el).sum(axis=0)
        centroid = (fn[:, None] * q_c).sum(axis=0) / fn.sum()
        loaded_radius = float((c - centroid) @ z_w)
        fz = float(force @ z_w)
        m_rr = -p.rolling_resistance_coefficient * max(fz, 0.0) * loaded_radius * math.tanh(
            spin * p.effective_rolling_radius_m / RR_FADE_SPEED_M_S)
        torque = torque + m_rr * e_y
        along = (q_c[:, 0] - c[0]) * x_w[0] + (q_c[:, 1] - c[1]) * x_w[1] + (q_c[:, 2] - c[2]) * x_w[2]
        return TyreForces(
            fx_N=float(force @ x_w), fy_N=float(force @ e_y), fz_N=fz,
            mx_N_m=float(torque @ x_w), my_N_m=float(torque @ e_y), mz_N_m=float(torque @ z_w),
            force_world_N=force, torque_world_N_m=torque, force_road_N=road_axes.T @ force,
            wft_axes=wft_axes, road_axes=road_axes, in_contact=True,
            n_contact_elements=int(ic.size), n_sliding_elements=int(np.count_nonzero(sliding)),
            contact_length_m=float(along.max() - along.min() + st.pitch), contact_point_m=centroid,
            loaded_radius_m=loaded_radius, ring_deflection_m=float(s_new),
            max_belt_deflection_m=float(np.max(np.abs(x_win[0::2]))),
            road_lookups=int(road_h.queries - queries0), elements_evaluated=n_eval,
        )

    def _redo(self, spent_lookups, dt, position, rotation, v, omega, road) -> TyreForces:
        """The step again with conservative culling (the state is still the old one);
        the lookups of the abandoned attempt are counted too."""
        out = self._evaluate(dt, position, rotation, v, omega, road, conservative=True)
        return dataclasses.replace(out, road_lookups=out.road_lookups + int(spent_lookups))

    def _cull(self, c, rot, z_w, e_y, road_h, i_c, w_belt, theta_belt, conservative):
        """Elements that may touch the road: ``(segment (unwrapped), index in segment, strip)``.

        Two levels of boxes bounded with :meth:`RoadSurface.height_upper_bound`:
        whole-width segments over the lower half of the tyre, then the
        sub-segment x strip cells of the live segments. A cell is kept if the
        road may rise above its lowest tread point. Normally the tread is placed
        with the predicted belt deflection ``w_belt, theta_belt`` and the ring
        offset, lowered by
        ``CULL_MARGIN_M`` (boxes widened alike); the caller redoes the step
        with ``conservative=True`` (undeformed tread, lowered by the margin for
        the small outward bulges of a bent belt) if the solved belt moved by
        more than the margin anywhere.
        """
        st = self._st
        r0, n_seg, q, h = st.r0, st.n_seg, st.cull_cells, st.ds

        def tips(t):
            """Tread points on the wheel plane at fractional node positions t (unwrapped),
            and a bound on how far the tread dips below the chord of a 1 / q segment."""
            i = np.floor(t).astype(np.intp)
            xi = t - i
            if conservative:
                w = np.zeros_like(t)
                dip = np.zeros_like(t)
                s = min(self._s, 0.0)
            else:
                w_a, w_b = w_belt[i % n_seg], w_belt[(i + 1) % n_seg]
                th_a, th_b = theta_belt[i % n_seg], theta_belt[(i + 1) % n_seg]
                shape, _ = _hermite(xi, h)
                w = shape[..., 0] * w_a + shape[..., 1] * th_a + shape[..., 2] * w_b + shape[..., 3] * th_b
                # The cubic's curvature is largest at a segment end; a chord of length l
                # is within curvature * l^2 / 8 of the curve.
                curv = np.maximum(np.abs(6 * (w_b - w_a) / h ** 2 - (4 * th_a + 2 * th_b) / h),
                                  np.abs(6 * (w_a - w_b) / h ** 2 + (2 * th_a + 4 * th_b) / h))
                dip = curv * (h / q) ** 2 / 8.0
                s = self._s
            phi = t * st.dphi
            e_r = np.multiply.outer(np.sin(phi), rot[:, 0]) - np.multiply.outer(np.cos(phi), rot[:, 2])
            return c + s * z_w + (r0 - w)[..., None] * e_r, dip

        def boxes(p00, p10, p01, p11, pad):
            lo = np.minimum(np.minimum(p00, p10), np.minimum(p01, p11)) - pad[..., None]
            hi = np.maximum(np.maximum(p00, p10), np.maximum(p01, p11)) + pad[..., None]
            return lo, hi

        # Level 1: whole segments of the lower half, full tread width.
        ints = np.arange(i_c - n_seg // 4, i_c + n_seg // 4)
        t1, dip1 = tips(np.arange(ints[0], ints[-1] + 2).astype(np.float64))
        half = 0.5 * self.params.tread_width_m * e_y
        left, right = t1 + half, t1 - half
        pad1 = st.sagitta + CULL_MARGIN_M + q * q * np.maximum(dip1[:-1], dip1[1:])
        lo, hi = boxes(left[:-1], left[1:], right[:-1], right[1:], pad1)
        bound = road_h.height_upper_bound(lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1],
                                          _block_size(st.segment_box, hi[:, :2] - lo[:, :2]))
        live = ints[bound > lo[:, 2]]
        if live.size == 0:
            empty = np.zeros(0, dtype=np.intp)
            return empty, empty, empty
        # Level 2: q sub-segments x strips of the live segments.
        t2, dip2 = tips(live[:, None] + np.arange(q + 1)[None, :] / q)
        corners = t2[:, :, None, :] + st.y_edges[None, None, :, None] * e_y  # (live, q+1, strips+1, 3)
        pad2 = st.sub_sagitta + CULL_MARGIN_M + np.maximum(dip2[:, :-1], dip2[:, 1:])[:, :, None]
        pad2 = np.broadcast_to(pad2, corners[:, :-1, :-1, 0].shape)
        lo, hi = boxes(corners[:, :-1, :-1], corners[:, 1:, :-1], corners[:, :-1, 1:], corners[:, 1:, 1:], pad2)
        bound = road_h.height_upper_bound(lo[..., 0], hi[..., 0], lo[..., 1], hi[..., 1],
                                          _block_size(st.cell_box, hi[..., :2] - lo[..., :2]))
        a, k, j = np.nonzero(bound > lo[..., 2])
        per = st.per_strip // q
        seg_g = np.repeat(live[a], per)
        sub = (k[:, None] * per + np.arange(per)[None, :]).ravel()
        return seg_g, sub, np.repeat(j, per)

    def _forget_bristles(self) -> None:
        """Zero the bristle deflections (only the elements that were in contact hold any)."""
        self._d[self._d_live] = 0.0
        self._d_live = (np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp))

    def _relaxed(self, dt):
        """Belt ``(w, theta)`` and ring relaxing without contact: fully in a static solve,
        else implicit Euler of the massless spring-dampers."""
        p = self.params
        if dt is None:
            return np.zeros_like(self._w), np.zeros_like(self._theta), 0.0
        k_ring = self.ring_law.stiffness(self._s)
        s = self._s * p.ring_damping_N_s_per_m / (p.ring_damping_N_s_per_m + k_ring * dt)
        # The free belt relaxes on its foundation (bending neglected in this rare transient).
        k_f, c_f = p.belt_foundation_stiffness_N_per_m2, p.belt_foundation_damping_N_s_per_m2
        decay = c_f / (c_f + k_f * dt)
        return self._w * decay, self._theta * decay, s

    def _moved(self, w_pred, theta_pred, w_new, theta_new, s_new) -> bool:
        """Could the tread have moved by CULL_MARGIN_M or more from where the culling
        placed it (see :meth:`_cull`)?

        Inside a segment the Hermite deflection moves by at most the nodal
        deflection change plus a quarter segment times the slope change.
        """
        dw = float(np.max(np.abs(w_new - w_pred))) + 0.25 * self._st.ds * float(np.max(np.abs(theta_new - theta_pred)))
        return dw + abs(s_new - self._s) >= CULL_MARGIN_M

    def _advected(self, phi_foot: float) -> tuple[np.ndarray, np.ndarray]:
        """The belt field ``(w, theta)`` carried along by the rotation since the last step.

        Material node ``i`` now sits where node ``i - shift`` sat (``shift`` the
        rotation in segment pitches); the field there is interpolated with the
        Hermite shape functions.
        """
        if self._phi_foot is None:
            return self._w, self._theta
        st = self._st
        turn = (phi_foot - self._phi_foot + math.pi) % (2.0 * math.pi) - math.pi
        t = np.arange(st.n_seg) - turn / st.dphi
        i = np.floor(t).astype(np.intp)
        xi = t - i
        a, b = i % st.n_seg, (i + 1) % st.n_seg
        shape, dshape = _hermite(xi, st.ds)
        quad = np.stack([self._w[a], self._theta[a], self._w[b], self._theta[b]], axis=-1)
        return (quad * shape).sum(axis=-1), (quad * dshape).sum(axis=-1)

    def _no_contact(self, wft_axes, road_axes, lookups, n_eval) -> TyreForces:
        """Zero forces (no element touches the road)."""
        zero = np.zeros(3)
        return TyreForces(
            fx_N=0.0, fy_N=0.0, fz_N=0.0, mx_N_m=0.0, my_N_m=0.0, mz_N_m=0.0,
            force_world_N=zero, torque_world_N_m=zero.copy(), force_road_N=zero.copy(),
            wft_axes=wft_axes, road_axes=road_axes, in_contact=False, n_contact_elements=0,
            n_sliding_elements=0, contact_length_m=0.0, contact_point_m=np.full(3, np.nan),
            loaded_radius_m=float("nan"), ring_deflection_m=float(self._s),
            max_belt_deflection_m=float(np.max(np.abs(self._w))), road_lookups=int(lookups),
            elements_evaluated=int(n_eval),
        )
