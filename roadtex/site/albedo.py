"""Surface reflectance of the virtual site, for rendering camera images.

Reflectance (albedo, in [0, 1]) is a deterministic closed-form function of
the position (x, y) in a section frame and of the surface there (label and,
on paving, the sett index), so the same spot looks the same in every image of
every camera. It is built from hashed lattice value noise: the integer lattice
coordinates of each octave are mixed with a seed by a 64-bit hash, the hashed
values are interpolated with a smoothstep, and a few octaves with cell sizes
spread over the grain sizes of the material are summed.

Materials (labels of :mod:`roadtex.site.sections`):

* granite setts: a per-sett base grey plus strong granular speckle from the
  mineral grains (quartz, feldspar, mica), which is what subset image
  correlation feeds on;
* joints: darker grit, speckled;
* ramp plate: painted steel, almost uniform (well under 1 % variation, long
  waves only), so image correlation has nothing to lock onto there, as in
  the thesis;
* floor: concrete with mild speckle; concrete block: fine speckle;
* reference plate: sprayed black-on-white DIC speckle.

Lattices are axis-aligned, which lets :meth:`SurfaceAlbedo.reflectance_grid`
evaluate a regular grid separably (a gather of hashed lattice rows and
columns) at a small fraction of the point-wise cost, with identical values.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roadtex.site.sections import CONCRETE, FLOOR, JOINT, PLATE, RAMP, STONE

# splitmix64 finaliser constants (Steele, Lea & Flood 2014): a fast full-avalanche 64-bit mix.
_MIX_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX_1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX_2 = np.uint64(0x94D049BB133111EB)
# Odd multipliers that spread the two lattice axes over the hash input before mixing.
_AXIS_X = np.uint64(0xD6E8FEB86659FD93)
_AXIS_Y = np.uint64(0xA0761D6478BD642F)
_U53 = 2.0**-53
# Variance of one octave: lattice values uniform in [-1, 1] have variance 1/3, and smoothstep
# interpolation keeps on average E[(1-s)^2 + s^2] = 26/35 of it per axis.
_OCTAVE_STD = float(np.sqrt((1.0 / 3.0) * (26.0 / 35.0) ** 2))
# Salt values separating the hash streams of the materials and of per-sett properties.
_SALT = {STONE: 11, JOINT: 23, RAMP: 37, FLOOR: 41, CONCRETE: 53, PLATE: 59}
_SALT_SETT_BASE = 101
_SALT_SETT_CONTRAST = 103
_OFFSET_SALT = 0x5EED


def _mix(h: np.ndarray) -> np.ndarray:
    """splitmix64 finaliser on a uint64 array (wrapping arithmetic is the point)."""
    with np.errstate(over="ignore"):
        h = (h + _MIX_GAMMA)
        h = (h ^ (h >> np.uint64(30))) * _MIX_1
        h = (h ^ (h >> np.uint64(27))) * _MIX_2
        return h ^ (h >> np.uint64(31))


def hash_uniform(ix: np.ndarray, iy: np.ndarray, seed: int) -> np.ndarray:
    """Uniform values in [0, 1) hashed from integer pairs and a seed (deterministic)."""
    ux = np.asarray(ix, dtype=np.int64).astype(np.uint64)
    uy = np.asarray(iy, dtype=np.int64).astype(np.uint64)
    with np.errstate(over="ignore"):
        h = _mix(np.uint64(seed & 0xFFFFFFFFFFFFFFFF) ^ (ux * _AXIS_X))
        h = _mix(h ^ (uy * _AXIS_Y))
    return (h >> np.uint64(11)).astype(np.float64) * _U53


def _smoothstep(t):
    return t * t * (3.0 - 2.0 * t)


def _octave_setup(cell_m: float, seed: int) -> tuple[float, float, float]:
    """Inverse cell size and the octave's lattice offset (in cells)."""
    # A hashed sub-cell offset per octave keeps lattice lines of different octaves
    # from coinciding at the origin.
    ox, oy = hash_uniform(np.array([0, 1]), np.array([0, 0]), seed ^ _OFFSET_SALT)
    return 1.0 / cell_m, float(ox), float(oy)


def value_noise(x: np.ndarray, y: np.ndarray, cell_m: float, seed: int) -> np.ndarray:
    """Smoothstep-interpolated hashed lattice noise at points, values in [-1, 1].

    Parameters
    ----------
    x, y : array_like
        Coordinates in metres (broadcast together).
    cell_m : float
        Lattice cell size (the grain size of the octave).
    seed : int
    """
    x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    inv, ox, oy = _octave_setup(cell_m, seed)
    gx, gy = x * inv + ox, y * inv + oy
    ix, iy = np.floor(gx), np.floor(gy)
    sx, sy = _smoothstep(gx - ix), _smoothstep(gy - iy)
    ix, iy = ix.astype(np.int64), iy.astype(np.int64)

    def v(dx, dy):
        return 2.0 * hash_uniform(ix + dx, iy + dy, seed) - 1.0

    row0 = v(0, 0) + sx * (v(1, 0) - v(0, 0))
    row1 = v(0, 1) + sx * (v(1, 1) - v(0, 1))
    return row0 + sy * (row1 - row0)


def value_noise_grid(x1d: np.ndarray, y1d: np.ndarray, cell_m: float, seed: int) -> np.ndarray:
    """:func:`value_noise` on the grid ``x1d[:, None], y1d[None, :]`` (same values, much faster)."""
    x1d = np.asarray(x1d, dtype=np.float64).ravel()
    y1d = np.asarray(y1d, dtype=np.float64).ravel()
    inv, ox, oy = _octave_setup(cell_m, seed)
    gx, gy = x1d * inv + ox, y1d * inv + oy
    fx, fy = np.floor(gx), np.floor(gy)
    sx, sy = _smoothstep(gx - fx), _smoothstep(gy - fy)
    ix, iy = fx.astype(np.int64), fy.astype(np.int64)
    lx = np.arange(ix.min(), ix.max() + 2)
    ly = np.arange(iy.min(), iy.max() + 2)
    lattice = 2.0 * hash_uniform(lx[:, None], ly[None, :], seed) - 1.0
    jx, jy = ix - lx[0], iy - ly[0]
    # Interpolate along x at every lattice column first (cheap: the lattice is coarser
    # than the grid), then along y; the arithmetic is that of the point version, term
    # for term, so both give identical values.
    # np.take gathers columns an order of magnitude faster than fancy indexing does.
    a0 = np.take(lattice, jx, axis=0)
    rows = a0 + sx[:, None] * (np.take(lattice, jx + 1, axis=0) - a0)
    r0 = np.take(rows, jy, axis=1)
    return r0 + sy[None, :] * (np.take(rows, jy + 1, axis=1) - r0)


@dataclasses.dataclass(frozen=True)
class SpeckleSpec:
    """Reflectance of one material: a base grey plus value-noise speckle.

    ``albedo = base + contrast * g(n)`` with ``n`` the octave sum normalised to
    unit standard deviation and ``g(n) = tanh(sharpness n) / tanh(sharpness)``
    (``g(n) = n`` for ``sharpness = 0``): a sharpness of 1.5-2 turns the smooth
    noise into grains with crisp edges while ``g(+-1) = +-1`` keeps ``contrast``
    the deviation at one standard deviation of the noise.

    Attributes
    ----------
    base : float
        Mean reflectance (for granite the per-sett base replaces it).
    contrast : float
        Albedo deviation at one noise standard deviation.
    grain_min_m, grain_max_m : float
        Smallest and largest octave cell size (grain sizes).
    octaves : int
        Number of octaves, cell sizes geometric between the two.
    sharpness : float
        Grain-edge sharpening, see above.
    """

    base: float
    contrast: float
    grain_min_m: float
    grain_max_m: float
    octaves: int = 4
    sharpness: float = 0.0

    def __post_init__(self):
        if not 0 < self.grain_min_m <= self.grain_max_m:
            raise ValueError("need 0 < grain_min_m <= grain_max_m")
        if self.octaves < 1:
            raise ValueError("octaves must be at least 1")

    @property
    def cells_m(self) -> np.ndarray:
        return np.geomspace(self.grain_min_m, self.grain_max_m, self.octaves)


def _granite():
    # Mineral grains of 0.5-3 mm; at ~0.3 mm/px that is 1.5-10 px speckles, the range
    # a 21-31 px correlation subset needs (about three speckles across).
    return SpeckleSpec(base=0.45, contrast=0.15, grain_min_m=0.5e-3, grain_max_m=3.0e-3, octaves=4, sharpness=1.8)


def _joint():
    return SpeckleSpec(base=0.18, contrast=0.07, grain_min_m=0.6e-3, grain_max_m=2.5e-3, octaves=3, sharpness=1.5)


def _ramp():
    # Painted plate: long waves only, tiny amplitude. Two octaves bound the normalised noise
    # to +-3.3, so the albedo stays within +-0.0033 (0.55 %) of the base everywhere.
    return SpeckleSpec(base=0.60, contrast=0.001, grain_min_m=40e-3, grain_max_m=120e-3, octaves=2, sharpness=0.0)


def _floor():
    # A swept concrete floor shows its sand and fine aggregate: enough speckle to correlate.
    return SpeckleSpec(base=0.42, contrast=0.10, grain_min_m=0.8e-3, grain_max_m=4.0e-3, octaves=3, sharpness=1.2)


def _concrete():
    return SpeckleSpec(base=0.50, contrast=0.06, grain_min_m=0.3e-3, grain_max_m=1.5e-3, octaves=3, sharpness=1.2)


def _plate():
    # Sprayed black-on-white DIC speckle: dots of 1-3 mm (3-10 px at the rig's scale),
    # high contrast and crisp edges, as the practice for image correlation asks.
    # Base and contrast keep the white paint below saturation at the road exposure.
    return SpeckleSpec(base=0.40, contrast=0.25, grain_min_m=0.8e-3, grain_max_m=3.0e-3, octaves=3, sharpness=3.0)


@dataclasses.dataclass(frozen=True)
class AlbedoParams:
    """Reflectance model of the site's materials.

    Attributes
    ----------
    stone, joint, ramp, floor, concrete, plate : SpeckleSpec
        One per surface label.
    sett_base_range : (float, float)
        Per-sett base grey of granite, uniform in this range (hashed from the sett index).
    sett_contrast_range : (float, float)
        Per-sett factor on the granite speckle contrast (grain and mica content vary).
    """

    stone: SpeckleSpec = dataclasses.field(default_factory=_granite)
    joint: SpeckleSpec = dataclasses.field(default_factory=_joint)
    ramp: SpeckleSpec = dataclasses.field(default_factory=_ramp)
    floor: SpeckleSpec = dataclasses.field(default_factory=_floor)
    concrete: SpeckleSpec = dataclasses.field(default_factory=_concrete)
    plate: SpeckleSpec = dataclasses.field(default_factory=_plate)
    sett_base_range: tuple[float, float] = (0.30, 0.60)
    sett_contrast_range: tuple[float, float] = (0.8, 1.2)

    def spec(self, label: int) -> SpeckleSpec:
        return {STONE: self.stone, JOINT: self.joint, RAMP: self.ramp, FLOOR: self.floor,
                CONCRETE: self.concrete, PLATE: self.plate}[int(label)]


class SurfaceAlbedo:
    """Reflectance of the site's surfaces as a closed-form function of position.

    Parameters
    ----------
    params : AlbedoParams
    seed : int
        Selects the noise realisation (all materials and setts).
    """

    def __init__(self, params: AlbedoParams = AlbedoParams(), seed: int = 0):
        self.params = params
        self.seed = int(seed) & 0xFFFFFFFFFFFFFFFF

    @classmethod
    def from_rng(cls, rng: np.random.Generator, params: AlbedoParams = AlbedoParams()) -> "SurfaceAlbedo":
        """An albedo whose seed is drawn from ``rng``."""
        return cls(params, int(rng.integers(0, 2**63 - 1)))

    def _seed(self, salt: int, octave: int = 0) -> int:
        h = hash_uniform(np.array([salt]), np.array([octave]), self.seed)[0]
        return int(h * 2**53)

    def sett_base(self, sett_index: np.ndarray) -> np.ndarray:
        """Base grey of granite setts by index."""
        lo, hi = self.params.sett_base_range
        return lo + (hi - lo) * hash_uniform(sett_index, np.zeros_like(sett_index), self._seed(_SALT_SETT_BASE))

    def sett_contrast(self, sett_index: np.ndarray) -> np.ndarray:
        """Speckle contrast factor of granite setts by index."""
        lo, hi = self.params.sett_contrast_range
        return lo + (hi - lo) * hash_uniform(sett_index, np.zeros_like(sett_index),
                                             self._seed(_SALT_SETT_CONTRAST))

    def _speckle(self, label: int, noise) -> np.ndarray:
        """Normalised speckle g(n) of a material; ``noise(cell, seed)`` evaluates one octave."""
        spec = self.params.spec(label)
        n = sum(noise(cell, self._seed(_SALT[label], k)) for k, cell in enumerate(spec.cells_m))
        n = n / (_OCTAVE_STD * np.sqrt(spec.octaves))
        if spec.sharpness > 0:
            return np.tanh(spec.sharpness * n) / np.tanh(spec.sharpness)
        return n

    def _combine(self, label, sett_index, speckle_of) -> np.ndarray:
        label = np.asarray(label)
        out = np.zeros(label.shape)
        for lab in np.unique(label):
            sel = label == lab
            spec = self.params.spec(lab)
            g = speckle_of(int(lab), sel)
            if lab == STONE and sett_index is not None:
                idx = np.asarray(sett_index)[sel]
                out[sel] = self.sett_base(idx) + spec.contrast * self.sett_contrast(idx) * g
            else:
                out[sel] = spec.base + spec.contrast * g
        return np.clip(out, 0.0, 1.0)

    def reflectance(self, x, y, label, sett_index=None) -> np.ndarray:
        """Reflectance at points.

        Parameters
        ----------
        x, y : array_like
            Positions in the section frame (metres).
        label : array_like of int
            Surface label at the points (see :data:`roadtex.site.sections.LABELS`).
        sett_index : array_like of int, optional
            Sett index at the points (used where the label is a stone; without
            it granite takes the base grey of its SpeckleSpec).

        Returns
        -------
        ndarray
            Reflectance in [0, 1], shape of the broadcast inputs.
        """
        x, y, label = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64),
                                          np.asarray(label))
        if sett_index is not None:
            sett_index = np.broadcast_to(np.asarray(sett_index, dtype=np.int64), x.shape)

        def speckle_of(lab, sel):
            return self._speckle(lab, lambda cell, seed: value_noise(x[sel], y[sel], cell, seed))

        return self._combine(label, sett_index, speckle_of)

    def reflectance_grid(self, x1d, y1d, label, sett_index=None) -> np.ndarray:
        """Reflectance on the grid ``x1d[:, None], y1d[None, :]`` (same values as :meth:`reflectance`).

        ``label`` (and ``sett_index``) have the grid's shape ``(len(x1d), len(y1d))``.
        """
        x1d = np.asarray(x1d, dtype=np.float64).ravel()
        y1d = np.asarray(y1d, dtype=np.float64).ravel()
        label = np.asarray(label)
        if label.shape != (x1d.size, y1d.size):
            raise ValueError(f"label has shape {label.shape}, grid is {(x1d.size, y1d.size)}")

        def speckle_of(lab, sel):
            # Whole-grid octaves are cheap; pick the material's nodes afterwards.
            return self._speckle(lab, lambda cell, seed: value_noise_grid(x1d, y1d, cell, seed)[sel])

        return self._combine(label, sett_index, speckle_of)
