"""The sections of the virtual test site: a quarter-car paving track, the trailer's
paving replica block with ramps, and the flat concrete block for friction tests.

Every section is a closed-form surface ``heights(x, y, step_m)`` in its own
frame (x along the track from the section start, y lateral, positive to the
left, z up, metres), so instruments can sample it at any resolution. ``step_m``
is the sampling step of the caller: texture waves shorter than ``2 * step_m``
are left out because an instrument sampling at that step averages them away.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import ndimage

from roadtex.site.paving import PavingLayout, PavingSpec
from roadtex.site.texture import SelfAffineTexture, TextureSpec
from roadtex.surface import iso8608

# Surface labels of the truth label map.
JOINT, STONE, RAMP, FLOOR, CONCRETE, PLATE = 0, 1, 2, 3, 4, 5
LABELS = {JOINT: "joint", STONE: "stone", RAMP: "ramp_plate", FLOOR: "floor", CONCRETE: "concrete",
          PLATE: "reference_plate"}


def texture_spec(cfg: dict) -> TextureSpec:
    """TextureSpec from a config block with ``rms_mm``, ``hurst`` and wavelengths in mm."""
    return TextureSpec(
        rms_m=cfg["rms_mm"] * 1e-3,
        hurst=cfg["hurst"],
        rolloff_wavelength_m=cfg["rolloff_wavelength_mm"] * 1e-3,
        cutoff_wavelength_m=cfg["cutoff_wavelength_mm"] * 1e-3,
    )


def paving_spec(cfg: dict) -> PavingSpec:
    """PavingSpec from the config block ``campaign.paving`` (lengths in mm, angles in degrees)."""
    mm = 1e-3
    return PavingSpec(
        sett_length_m=cfg["sett_length_mm"] * mm,
        sett_width_m=cfg["sett_width_mm"] * mm,
        sett_size_sd_m=cfg["sett_size_sd_mm"] * mm,
        joint_min_m=cfg["joint_width_mm"][0] * mm,
        joint_max_m=cfg["joint_width_mm"][1] * mm,
        position_jitter_m=cfg["position_jitter_mm"] * mm,
        rotation_sd_deg=cfg["rotation_sd_deg"],
        crown_mean_m=cfg["crown_mm"] * mm,
        crown_sd_m=cfg["crown_sd_mm"] * mm,
        tilt_sd_deg=cfg["tilt_sd_deg"],
        height_offset_sd_m=cfg["height_offset_sd_mm"] * mm,
        arris_radius_m=cfg["arris_radius_mm"] * mm,
        joint_depth_m=cfg["joint_depth_mm"] * mm,
        joint_fill_rms_m=cfg["joint_fill_rms_mm"] * mm,
    )


class Unevenness:
    """Long-wave unevenness: an isotropic random field with an ISO 8608 profile PSD.

    Synthesised on a coarse grid (it holds only long waves) and interpolated
    cubically, so it can be evaluated at arbitrary points.
    """

    def __init__(self, gd0_m3: float, waviness: float, bounds, step_m: float, max_cpm: float,
                 rng: np.random.Generator):
        x_min, x_max, y_min, y_max = bounds
        pad = 4 * step_m
        self.x0, self.y0, self.step = x_min - pad, y_min - pad, step_m
        nx = int(np.ceil((x_max - x_min + 2 * pad) / step_m)) + 1
        ny = int(np.ceil((y_max - y_min + 2 * pad) / step_m)) + 1
        # The field must be periodic-free over the section, so synthesise on a square domain
        # at least as long as the section in both directions and crop.
        n = max(nx, ny)
        field = iso8608.synthesize_field_2d(gd0_m3, (n, n), step_m, step_m, rng, waviness=waviness,
                                            band_cpm=(1.0 / (n * step_m), max_cpm))
        self.field = field[:nx, :ny]

    def __call__(self, x, y):
        ix = (np.asarray(x) - self.x0) / self.step
        iy = (np.asarray(y) - self.y0) / self.step
        coords = np.stack([np.ravel(ix), np.ravel(iy)])
        return ndimage.map_coordinates(self.field, coords, order=3, mode="nearest").reshape(np.shape(ix))


class PointSampler:
    """Evaluates a texture at the selected points (any point set)."""

    def __call__(self, texture, x, y, lam, mask):
        return texture.heights(x[mask], y[mask], lam)


class GridSampler:
    """Evaluates each texture once on a whole regular grid and picks the selected nodes."""

    def __init__(self, x1d, y1d):
        self.x1d, self.y1d, self._cache = x1d, y1d, {}

    def layout(self, layout):
        """Sett tops and indices of a paving layout on the whole grid (cached)."""
        key = ("layout", id(layout))
        if key not in self._cache:
            self._cache[key] = layout.evaluate_grid(self.x1d, self.y1d)
        return self._cache[key]

    def __call__(self, texture, x, y, lam, mask):
        key = (id(texture), lam)
        if key not in self._cache:
            self._cache[key] = texture.heights_grid(self.x1d, self.y1d, lam)
        return self._cache[key][mask]


@dataclasses.dataclass
class Segment:
    """A stretch of a section along x with one kind of surface (known geometry)."""

    name: str
    x_start_m: float
    x_end_m: float
    surface: str
    rise_m: float | None = None
    cross_slope_m_per_m: float | None = None


class Section:
    """A surface of the virtual site. Subclasses implement :meth:`evaluate`."""

    name: str
    kind: str
    surface_name: str
    length_m: float
    width_m: float
    segments: list[Segment]

    @property
    def bounds(self):
        return (0.0, self.length_m, -0.5 * self.width_m, 0.5 * self.width_m)

    def evaluate(self, x, y, step_m, heights=True, sampler=None):  # pragma: no cover - abstract
        raise NotImplementedError

    def heights(self, x, y, step_m: float) -> np.ndarray:
        """True heights in metres seen by an instrument sampling at ``step_m``."""
        return self.evaluate(x, y, step_m)[0]

    def labels(self, x, y) -> np.ndarray:
        """Surface label (see :data:`LABELS`) at points."""
        return self.evaluate(x, y, None, heights=False)[1]

    def grid(self, step_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Heights and labels on the section's regular grid (x from 0, y centred)."""
        x = np.arange(int(round(self.length_m / step_m)) + 1) * step_m
        y = -0.5 * self.width_m + np.arange(int(round(self.width_m / step_m)) + 1) * step_m
        xx, yy = np.meshgrid(x, y, indexing="ij")
        z, lab = self.evaluate(xx, yy, step_m, sampler=GridSampler(x, y))
        return x, y, z, lab

    def describe(self) -> dict:
        return {
            "kind": self.kind,
            "surface": self.surface_name,
            "length_m": float(self.length_m),
            "width_m": float(self.width_m),
            "segments": [{"name": s.name, "x_start_m": float(s.x_start_m), "x_end_m": float(s.x_end_m),
                          "surface": s.surface, **({} if s.rise_m is None else {"rise_m": float(s.rise_m)}),
                          **({} if s.cross_slope_m_per_m is None
                             else {"cross_slope_m_per_m": float(s.cross_slope_m_per_m)})}
                         for s in self.segments],
        }


class PavingSurface:
    """Paving heights: unevenness + sett tops with granite texture, or grit-filled joints."""

    def __init__(self, spec: PavingSpec, bounds, stone_texture: SelfAffineTexture,
                 joint_texture: SelfAffineTexture, unevenness: Unevenness | None, rng):
        self.spec = spec
        self.layout = PavingLayout(spec, bounds, rng)
        self.stone_texture = stone_texture
        self.joint_texture = joint_texture
        self.unevenness = unevenness

    def evaluate(self, x, y, step_m, heights=True, sampler=None, mask=None):
        """Heights and labels at ``x[mask], y[mask]`` (all points when mask is None)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        if mask is None:
            mask = np.ones(x.shape, dtype=bool)
        sampler = sampler or PointSampler()
        px, py = x[mask], y[mask]
        if isinstance(sampler, GridSampler):
            top, index = sampler.layout(self.layout)
            top, index = top[mask], index[mask]
        else:
            top, index = self.layout.evaluate(px, py)
        on_stone = index >= 0
        lab = np.where(on_stone, STONE, JOINT)
        if not heights:
            return None, lab
        lam = None if step_m is None else 2 * step_m
        z = np.where(on_stone, np.nan_to_num(top), -self.spec.joint_depth_m)
        stone_mask, joint_mask = mask.copy(), mask.copy()
        stone_mask[mask] = on_stone
        joint_mask[mask] = ~on_stone
        z[on_stone] += sampler(self.stone_texture, x, y, lam, stone_mask)
        z[~on_stone] += sampler(self.joint_texture, x, y, lam, joint_mask)
        x, y = px, py
        if self.unevenness is not None:
            z = z + self.unevenness(x, y)
        return z, lab


class PavingTrack(Section):
    """The quarter-car track: a straight stretch of Belgian paving."""

    kind = "paving"
    surface_name = "granite_paving"

    def __init__(self, name, length_m, width_m, surface: PavingSurface):
        self.name, self.length_m, self.width_m, self.surface = name, length_m, width_m, surface
        self.segments = [Segment("paving", 0.0, length_m, "granite_paving")]

    def evaluate(self, x, y, step_m, heights=True, sampler=None):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        z, lab = self.surface.evaluate(x, y, step_m, heights, sampler)
        return (None if z is None else z.reshape(x.shape)), lab.reshape(x.shape)


class TrailerBlock(Section):
    """A 1 m paving replica block on the floor with smooth on and off ramps.

    Along x: floor approach, on-ramp (a painted plate rising at ``ramp_angle_deg``
    to the block's nominal sett-top plane), the block (a concrete cast of a
    paving section), off-ramp, floor exit.
    """

    kind = "paving_block_with_ramps"
    #: Segment names and surfaces in order along x (the geometry sets their ends).
    LAYOUT = (("approach", "floor"), ("on_ramp", "ramp_plate"), ("block", "granite_paving_replica"),
              ("off_ramp", "ramp_plate"), ("exit", "floor"))
    surface_name = "granite_paving_replica"

    def __init__(self, name, width_m, block_length_m, block_height_m, ramp_angle_deg, approach_m,
                 surface: PavingSurface, ramp_texture: SelfAffineTexture, floor_texture: SelfAffineTexture):
        if not 0 < ramp_angle_deg < 90:
            raise ValueError("ramp_angle_deg must lie in (0, 90)")
        self.name, self.width_m = name, width_m
        self.block_height_m = block_height_m
        self.ramp_length_m = block_height_m / np.tan(np.deg2rad(ramp_angle_deg))
        a, r, b = approach_m, self.ramp_length_m, block_length_m
        self.x_on, self.x_block, self.x_off, self.x_exit = a, a + r, a + r + b, a + 2 * r + b
        self.length_m = a + 2 * r + b + approach_m
        self.surface, self.ramp_texture, self.floor_texture = surface, ramp_texture, floor_texture
        ends = (0.0, self.x_on, self.x_block, self.x_off, self.x_exit, self.length_m)
        rises = (None, block_height_m, None, -block_height_m, None)
        # The layout states the ramps' rises (a tape measure), not their lean across: stating them
        # level moves the default study's diagnosis onto a residual it cannot yet name
        # (docs/diagnosis.md, Next), so the modelled plates take their edges' lean.
        self.segments = [Segment(name, ends[k], ends[k + 1], surface, rises[k])
                         for k, (name, surface) in enumerate(self.LAYOUT)]

    def evaluate(self, x, y, step_m, heights=True, sampler=None):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        sampler = sampler or PointSampler()
        on_block = (x >= self.x_block) & (x < self.x_off)
        on_ramp = ((x >= self.x_on) & (x < self.x_block)) | ((x >= self.x_off) & (x < self.x_exit))
        lab = np.full(x.shape, FLOOR)
        lab[on_ramp] = RAMP
        z = np.zeros(x.shape) if heights else None
        lam = None if step_m is None else 2 * step_m
        if on_block.any():
            zb, lb = self.surface.evaluate(x, y, step_m, heights, sampler, mask=on_block)
            lab[on_block] = lb
            if heights:
                z[on_block] = self.block_height_m + zb
        if not heights:
            return None, lab
        rise = np.clip((x - self.x_on) / self.ramp_length_m, 0, 1) * np.clip((self.x_exit - x) / self.ramp_length_m, 0, 1)
        ramp_z = self.block_height_m * np.minimum(rise, 1.0)
        z[on_ramp] = ramp_z[on_ramp] + sampler(self.ramp_texture, x, y, lam, on_ramp)
        floor = lab == FLOOR
        z[floor] = sampler(self.floor_texture, x, y, lam, floor)
        return z, lab


class ConcreteBlock(Section):
    """The flat concrete block of the friction tests, finely textured."""

    kind = "flat_concrete"
    surface_name = "concrete"

    def __init__(self, name, length_m, width_m, texture: SelfAffineTexture, tilt, rng):
        self.name, self.length_m, self.width_m, self.texture = name, length_m, width_m, texture
        # A cast block is never quite level: a small random tilt, as a scanner would see it.
        self.gx, self.gy = np.tan(np.deg2rad(tilt) * rng.standard_normal(2))
        self.segments = [Segment("block", 0.0, length_m, "concrete")]

    def evaluate(self, x, y, step_m, heights=True, sampler=None):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        sampler = sampler or PointSampler()
        lab = np.full(x.shape, CONCRETE)
        if not heights:
            return None, lab
        lam = None if step_m is None else 2 * step_m
        everywhere = np.ones(x.shape, dtype=bool)
        return self.gx * x + self.gy * y + sampler(self.texture, x, y, lam, everywhere).reshape(x.shape), lab


class ReferencePlate(Section):
    """A speckle-painted granite surface plate: the stereo rig's flatness reference.

    Its face is a plane but for the bow a certified plate may keep within its
    flatness tolerance: a paraboloid with ``bow_m`` between the centre and the
    corners (positive: convex). Not a section of the road: the rig images it
    once, in the calibration session, to measure its own systematic depth error.
    """

    kind = "reference_plate"
    surface_name = "reference_plate"

    def __init__(self, length_m: float, width_m: float, bow_m: float):
        self.name, self.length_m, self.width_m, self.bow_m = "reference_plate", length_m, width_m, bow_m
        self.segments = [Segment("plate", 0.0, length_m, "reference_plate")]

    def evaluate(self, x, y, step_m, heights=True, sampler=None):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        lab = np.full(x.shape, PLATE)
        if not heights:
            return None, lab
        u = (x - 0.5 * self.length_m) / (0.5 * self.length_m)
        v = y / (0.5 * self.width_m)
        return self.bow_m * (1.0 - 0.5 * (u * u + v * v)), lab


def build_site(cfg: dict, seed: int) -> dict[str, Section]:
    """All sections of the virtual site from the ``campaign`` config block.

    Each component draws from its own child of one ``SeedSequence``, so adding
    a component later does not change the others.
    """
    names = ["qc_track", "trailer_block", "concrete_block"]
    seqs = dict(zip(names, np.random.SeedSequence(seed).spawn(len(names))))
    pav = paving_spec(cfg["paving"])
    tex = cfg["textures"]
    sections: dict[str, Section] = {}

    def paving_surface(bounds, ss, with_unevenness=True):
        r_layout, r_stone, r_joint, r_uneven = (np.random.default_rng(s) for s in ss.spawn(4))
        unev = None
        if with_unevenness:
            u = cfg["unevenness"]
            gd0 = u["gd0_m3"] if u.get("gd0_m3") is not None else iso8608.CLASS_GEOMETRIC_MEAN_M3[u["iso_class"]]
            unev = Unevenness(gd0, u["waviness"], bounds, u["grid_step_mm"] * 1e-3, u["max_frequency_cpm"], r_uneven)
        joint_tex = SelfAffineTexture(TextureSpec(pav.joint_fill_rms_m, 0.5, 0.02, 0.5e-3), r_joint)
        return PavingSurface(pav, bounds, SelfAffineTexture(texture_spec(tex["granite"]), r_stone), joint_tex,
                             unev, r_layout)

    q = cfg["qc_track"]
    qt = PavingTrack("qc_track", q["length_m"], q["width_m"], None)
    qt.surface = paving_surface(qt.bounds, seqs["qc_track"])
    sections["qc_track"] = qt

    t = cfg["trailer_block"]
    s_pav, s_ramp, s_floor = seqs["trailer_block"].spawn(3)
    tb = TrailerBlock("trailer_block", t["width_m"], t["block_length_m"], t["block_height_mm"] * 1e-3,
                      t["ramp_angle_deg"], t["approach_m"], None,
                      SelfAffineTexture(texture_spec(tex["ramp_plate"]), np.random.default_rng(s_ramp)),
                      SelfAffineTexture(texture_spec(tex["floor"]), np.random.default_rng(s_floor)))
    # The replica was cast from a mould of a paving stretch: same paving statistics, and
    # optionally the long-wave unevenness of that stretch (its 1 m share is small).
    tb.surface = paving_surface((tb.x_block, tb.x_off, -0.5 * tb.width_m, 0.5 * tb.width_m), s_pav,
                                with_unevenness=t["replica_keeps_unevenness"])
    sections["trailer_block"] = tb

    c = cfg["concrete_block"]
    s_tex, s_tilt = seqs["concrete_block"].spawn(2)
    sections["concrete_block"] = ConcreteBlock(
        "concrete_block", c["length_m"], c["width_m"],
        SelfAffineTexture(texture_spec(tex["concrete"]), np.random.default_rng(s_tex)),
        c["tilt_sd_deg"], np.random.default_rng(s_tilt))
    return sections
