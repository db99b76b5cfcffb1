"""The measured trailer runs of the virtual site: what the wheel-force transducers log.

Each repeat is a *reference-fidelity* simulation of the site's physical
trailer (``campaign.trailer``, ``campaign.tyre``) towed over the trailer block:
the left wheel on the true surface (the site model sampled at
``true_road_step_mm``, textured ramps included), the right wheel on the true
floor beside the block, the tyre at ``tyre_resolution`` (double by default),
true signals at ``simulation_rate_Hz`` (4 kHz). The WFT sensor model
(:mod:`roadtex.site.instruments.wft`) turns them into the logged ``wft/*.csv``.
Between repeats the driver's lateral track varies (``track_y_sd_mm``) and the
light-gate start mark has its own error (``start_mark_sd_mm``). Locked-wheel
repeats (``wft.locked_repeats``, ``brake="locked"``) are the same world towed
with both wheels braked to a stop: the tyres slide, and the measured wheel's
``-Fx / Fz`` is the road's friction (numbered from 1, with seed streams of
their own; the free runs' draws are unchanged by them).

The measured world is assembled in a :class:`MeasuredWorld` (roads, trailer,
tyre, numerical settings and signal processors) before it is simulated, and
the configured physical *effects* (``campaign.wft.effects``) act on it there:
a change of the world never touches the pipeline's own simulation, which only
ever sees the logged files. Each effect is a function registered in
:data:`EFFECTS`; the truth record of a run lists the effects applied.
"""

from __future__ import annotations

import dataclasses
import math
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.campaign.manifest import TRUTH_DIR
from roadtex.campaign.wft import WFT_CHANNELS
from roadtex.site.instruments.wft import WftSensorSpec, record, write_wft_csv
from roadtex.site.sections import TrailerBlock, build_site
from roadtex.surface.grid import RoadGrid
from roadtex.vehicle.extension import ENVELOPING_PARAMETER, ModelExtension, mu_sections
from roadtex.vehicle.road_surface import DEFAULT_MU, RoadSurface
from roadtex.vehicle.runout import MAX_RUNOUT_M, RadialRunout
from roadtex.vehicle.runs import SimulationSettings, simulate_trailer
from roadtex.vehicle.trailer import WHEELS, TrailerParams
from roadtex.vehicle.tyre import TyreParams

WFT_DIR = "wft"
SECTION = "trailer_block"
RAMP_SURFACE = "ramp_plate"
# Sinusoids per hand-made ramp: enough for a random-looking waviness over its band.
_RAMP_MODES = 24
# The floor under the right wheel is evaluated over its track plus this margin each side.
_FLOOR_HALF_WIDTH_M = 0.2
# The level extension before the section and after it, covered by the floor grid.
_FLOOR_MARGIN_M = 0.5
# Child seeds of a repeat, in order (adding one later leaves the others unchanged).
_SEED_STREAMS = ("track", "start_mark", "sensor", "effects", "wheel_angle")
#: How a run's wheels turn: free rolling, or locked by the brakes (sliding: the skid test).
BRAKES = ("free", "locked")


def _brake(brake: str) -> str:
    if brake not in BRAKES:
        raise ValueError(f"a trailer run's brake must be one of {', '.join(BRAKES)}, got {brake!r}")
    return brake


def run_id(cfg: dict, repeat: int, brake: str = "free") -> str:
    """Name of a repeat's log: ``trailer_<speed>kmh_r<k>``, a locked-wheel one ``trailer_<speed>kmh_locked_r<k>``."""
    tag = "_locked" if _brake(brake) == "locked" else ""
    return f"trailer_{cfg['wft']['speed_kmh']:g}kmh{tag}_r{repeat}"


def repeats(cfg: dict, brake: str = "free") -> list[int]:
    """The repeat numbers of the free-rolling runs (``wft.repeats``) or the locked-wheel ones
    (``wft.locked_repeats``, 0 by default)."""
    key = "locked_repeats" if _brake(brake) == "locked" else "repeats"
    return list(range(1, int(cfg["wft"].get(key, 0)) + 1))


def log_file(cfg: dict, repeat: int, brake: str = "free") -> str:
    return f"{WFT_DIR}/{run_id(cfg, repeat, brake)}.csv"


def truth_files(cfg: dict, repeat: int, brake: str = "free") -> list[str]:
    rid = run_id(cfg, repeat, brake)
    return [f"{TRUTH_DIR}/{WFT_DIR}/{rid}.parquet", f"{TRUTH_DIR}/{WFT_DIR}/{rid}.json"]


def _streams(seed: int, repeat: int, brake: str = "free") -> dict:
    # A locked run has streams of its own; the free runs' are those they always had. The extra word is 1:
    # SeedSequence pads its entropy with zeros, so a trailing 0 would give the free run's streams again.
    key = [seed, 7, repeat] + ([1] if _brake(brake) == "locked" else [])
    seqs = np.random.SeedSequence(key).spawn(len(_SEED_STREAMS))
    return {name: np.random.default_rng(s) for name, s in zip(_SEED_STREAMS, seqs)}


def _start_mark(cfg: dict, repeat: int, brake: str = "free") -> tuple[float, float]:
    """True axle start and the start mark the log reports (light-gate error)."""
    w = cfg["wft"]
    rng = _streams(int(cfg["seed"]), repeat, brake)["start_mark"]
    true_x = float(w["start_x_m"])
    return true_x, true_x + float(w.get("start_mark_sd_mm", 0.0)) * 1e-3 * float(rng.standard_normal())


def manifest_entry(cfg: dict, repeat: int, brake: str = "free") -> dict:
    """The manifest record of a repeat (written by the campaign's core part)."""
    w = cfg["wft"]
    _, mark = _start_mark(cfg, repeat, brake)
    entry = {
        "id": f"wft_{run_id(cfg, repeat, brake)}", "instrument": "wheel_force_transducer", "section": SECTION,
        "file": log_file(cfg, repeat, brake), "format": "wft_csv",
        "units": {"force": "N", "moment": "N m", "angle": "rad", "time": "s"},
        "metadata": {
            "vehicle": "trailer", "speed_kmh": float(w["speed_kmh"]),
            "sample_rate_Hz": float(w["sensor"]["sample_rate_Hz"]),
            "wheels": list(WHEELS), "wheel_on_section": "left", "x_start_m": round(mark, 6), "repeat": int(repeat),
            "model": "roadtex virtual wheel-force transducers on both hubs",
            "start": "x_start_m: axle at the first sample, from the light-gate start mark",
        },
    }
    if brake == "locked":
        entry["metadata"]["brake"] = "locked"
    return entry


@dataclasses.dataclass
class MeasuredWorld:
    """Everything a measured run is simulated and recorded with; effects edit it.

    Attributes
    ----------
    left_road, right_road : RoadSurface
        True surfaces under the left (block) and right (floor) wheels.
    trailer : TrailerParams
    tyre : TyreParams
    settings : SimulationSettings
    sensor : WftSensorSpec
    left_track_y_m : float
    segments : list of Segment
        The block's segments along x (floor, ramps, paving), for effects
        confined to a surface.
    seed : int
        The campaign seed: a physical property an effect draws (the shape of
        a hand-made ramp) comes from it, so it is the same in every repeat.
    true_processors, log_processors : list of callables
        ``f(series) -> series`` applied to the true series before the sensor,
        and to the log after it (in order).
    left_runout : RadialRunout or None
        The left (measured) tyre's radial run-out against its wheel angle.
    left_start_angle_rad : float
        The left wheel's angle at the first sample (the encoder's reading), drawn per repeat.
    """

    left_road: RoadSurface
    right_road: RoadSurface
    trailer: TrailerParams
    tyre: TyreParams
    settings: SimulationSettings
    sensor: WftSensorSpec
    left_track_y_m: float
    segments: list = dataclasses.field(default_factory=list)
    seed: int = 0
    true_processors: list = dataclasses.field(default_factory=list)
    log_processors: list = dataclasses.field(default_factory=list)
    left_runout: RadialRunout | None = None
    left_start_angle_rad: float = 0.0


def _effect_wft_gain(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """A transducer channel reads ``gain`` times the true load (a calibration error)."""
    wheel, channel, gain = params.get("wheel", "left"), params["channel"], float(params["gain"])
    if wheel not in WHEELS or channel not in WFT_CHANNELS:
        raise ValueError(f"effect wft_gain: wheel must be one of {WHEELS} and channel one of {WFT_CHANNELS}, "
                         f"got {wheel!r}, {channel!r}")
    column = f"{wheel}_{channel}"

    def scale(series: pd.DataFrame) -> pd.DataFrame:
        out = series.copy()
        out[column] = out[column] * gain
        return out

    world.log_processors.append(scale)
    return {"wheel": wheel, "channel": channel, "gain": gain}


def _wheel_channels(name: str, params: dict, key: str = "channels") -> tuple[str, list[str]]:
    wheel = params.get("wheel", "left")
    channels = params.get(key, list(WFT_CHANNELS))
    channels = [channels] if isinstance(channels, str) else list(channels)
    if wheel not in WHEELS or not channels or any(c not in WFT_CHANNELS for c in channels):
        raise ValueError(f"effect {name}: wheel must be one of {WHEELS} and {key} among {WFT_CHANNELS}, "
                         f"got {wheel!r}, {channels!r}")
    return wheel, channels


def _effect_wft_lag(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """The transducer's channels lag the load by ``lag_s`` (signal conditioning or DAQ delay)."""
    wheel, channels = _wheel_channels("wft_lag", params)
    lag = float(params["lag_s"])
    if not (math.isfinite(lag) and 0 <= lag < 1.0):
        raise ValueError(f"effect wft_lag: lag_s must lie in [0, 1) s, got {lag!r}")

    def delay(log: pd.DataFrame) -> pd.DataFrame:
        out = log.copy()
        t = out["time_s"].to_numpy()
        for c in channels:
            col = f"{wheel}_{c}"
            # Before the first sample the transducer still shows the first load.
            out[col] = np.interp(t - lag, t, out[col].to_numpy())
        return out

    world.log_processors.append(delay)
    return {"wheel": wheel, "channels": channels, "lag_s": lag}


def _effect_wft_crosstalk(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """A channel reads ``coefficient`` times another channel of the same wheel on top of its own load."""
    wheel, (source,) = _wheel_channels("wft_crosstalk", {**params, "channels": [params["from"]]})
    _, (target,) = _wheel_channels("wft_crosstalk", {**params, "channels": [params["to"]]})
    k = float(params["coefficient"])
    if source == target or not (math.isfinite(k) and abs(k) < 0.5):
        raise ValueError(f"effect wft_crosstalk: from and to must differ and |coefficient| < 0.5, got "
                         f"{source!r}, {target!r}, {k!r}")

    def leak(log: pd.DataFrame) -> pd.DataFrame:
        out = log.copy()
        out[f"{wheel}_{target}"] = out[f"{wheel}_{target}"] + k * log[f"{wheel}_{source}"]
        return out

    world.log_processors.append(leak)
    return {"wheel": wheel, "from": source, "to": target, "coefficient": k}


def _effect_tyre_calibration(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """The physical tyre is stiffer or more damped than its parameters say (a mis-calibrated model)."""
    factors = {"vertical_stiffness_N_per_m": float(params.get("stiffness_factor", 1.0)),
               "ring_damping_N_s_per_m": float(params.get("damping_factor", 1.0))}
    if any(not (math.isfinite(f) and 0.2 < f < 5.0) for f in factors.values()):
        raise ValueError(f"effect tyre_calibration: factors must lie in (0.2, 5), got {factors}")
    world.tyre = ModelExtension(tyre_factors=factors).tyre(world.tyre)
    return {"factors": factors, **{k: getattr(world.tyre, k) for k in factors}}


def _effect_tyre_enveloping(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """The physical tyre envelops short-wave road differently: its belt is ``bending_factor`` times as
    stiff in bending as the model's (the tyre's static vertical stiffness stays the calibrated one)."""
    f = float(params["bending_factor"])
    if not (math.isfinite(f) and 0.1 < f < 10.0):
        raise ValueError(f"effect tyre_enveloping: bending_factor must lie in (0.1, 10), got {f!r}")
    world.tyre = ModelExtension(tyre_factors={ENVELOPING_PARAMETER: f}).tyre(world.tyre)
    # The bending length over which the belt spreads an obstacle goes with (EI / k_f)^(1/4).
    return {"bending_factor": f, "bending_length_factor": f ** 0.25,
            ENVELOPING_PARAMETER: getattr(world.tyre, ENVELOPING_PARAMETER)}


def _effect_axle_mode(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """The trailer's axle has a structural mode: a modal mass ``mass_kg`` (part of each hub's mass) on a
    spring to the hub tuned to ``frequency_Hz``, ``damping_ratio`` (0.05) of critical."""
    mode = {"frequency_Hz": float(params["frequency_Hz"]), "mass_kg": float(params["mass_kg"]),
            "damping_ratio": float(params.get("damping_ratio", 0.05))}
    if not (0 < mode["frequency_Hz"] < 500 and 0 < mode["damping_ratio"] < 1):
        raise ValueError(f"effect axle_mode: need 0 < frequency_Hz < 500 and 0 < damping_ratio < 1, got {params!r}")
    # The trailer checks that the modal mass is part of the hub's mass.
    world.trailer = ModelExtension(axle_mode=mode).trailer(world.trailer)
    return mode


def _effect_tyre_runout(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """The measured wheel's tyre is out of round: ``order<k>_mm`` amplitudes at wheel orders 1 and 2,
    phases ``phase<k>_deg`` against the encoder's angle (drawn from the campaign seed if not given: the
    same tyre in every repeat). Every repeat starts at its own wheel angle (:func:`measured_world`)."""
    amps, phases = [], []
    shape = np.random.default_rng(np.random.SeedSequence([int(world.seed), 0x52554E]))
    drawn = shape.uniform(0.0, 360.0, 2)
    for k in (1, 2):
        a = float(params.get(f"order{k}_mm", 0.0))
        if not (math.isfinite(a) and 0 <= a < MAX_RUNOUT_M * 1e3):
            raise ValueError(f"effect tyre_runout: order{k}_mm must lie in [0, {MAX_RUNOUT_M * 1e3:g}), got {a!r}")
        amps.append(a * 1e-3)
        phases.append(math.radians(float(params.get(f"phase{k}_deg", drawn[k - 1]))))
    if not any(amps):
        raise ValueError("effect tyre_runout: give order1_mm or order2_mm (> 0)")
    world.left_runout = RadialRunout.from_orders(amps, phases)
    return {"order1_mm": amps[0] * 1e3, "order2_mm": amps[1] * 1e3,
            "phase1_deg": math.degrees(phases[0]), "phase2_deg": math.degrees(phases[1]),
            "start_angle_rad": world.left_start_angle_rad,
            "coefficients_m": [list(c) for c in world.left_runout.coefficients_m]}


def _ramp_ranges(world: MeasuredWorld, name: str) -> list[tuple[float, float]]:
    ramps = [(float(s.x_start_m), float(s.x_end_m)) for s in world.segments if s.surface == RAMP_SURFACE]
    if not ramps:
        raise ValueError(f"effect {name}: the measured world has no {RAMP_SURFACE!r} segment")
    return ramps


def ramp_unevenness_profile(x_m: np.ndarray, ramps: list[tuple[float, float]], rms_m: float,
                            wavelengths_m: tuple[float, float], seed: int) -> np.ndarray:
    """Height deviation of hand-made ramps from their plane along ``x_m``, m.

    Each ramp gets its own sum of random-phase sinusoids with wavelengths
    spread log-uniformly over ``wavelengths_m`` and equal amplitudes (a
    trowelled plate's waviness), tapered by a half sine so the ramp still
    meets the floor and the block, and scaled so the tapered profile's rms
    over the ramp is ``rms_m``. Zero outside the ramps. Drawn from ``seed``
    alone: the same physical ramps in every repeat.
    """
    x = np.asarray(x_m, dtype=np.float64)
    out = np.zeros_like(x)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x7A4D]))
    lo, hi = wavelengths_m
    for x0, x1 in ramps:
        lam = np.exp(rng.uniform(np.log(lo), np.log(hi), _RAMP_MODES))
        phase = rng.uniform(0, 2 * np.pi, _RAMP_MODES)
        xr = np.linspace(x0, x1, 2001)
        def shape(xx):
            u = np.clip((xx - x0) / (x1 - x0), 0.0, 1.0)
            return np.sin(np.pi * u) * np.sum(np.cos(2 * np.pi * (xx - x0)[:, None] / lam + phase), axis=-1)
        scale = rms_m / float(np.sqrt(np.mean(shape(xr) ** 2)))
        inside = (x >= x0) & (x < x1)
        out[inside] = scale * shape(x[inside])
    return out


def _effect_ramp_unevenness(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """The hand-made ramp plates are wavy where the pipeline models them as planes (thesis's smooth ramps)."""
    rms = float(params["rms_mm"]) * 1e-3
    lo = float(params.get("min_wavelength_mm", 50.0)) * 1e-3
    hi = float(params.get("max_wavelength_mm", 300.0)) * 1e-3
    if not (math.isfinite(rms) and 0 < rms < 0.02 and 0 < lo < hi):
        raise ValueError(f"effect ramp_unevenness: need 0 < rms_mm < 20 and 0 < min_wavelength_mm < "
                         f"max_wavelength_mm, got {params!r}")
    ramps = _ramp_ranges(world, "ramp_unevenness")
    g = world.left_road.grid
    x = g.x
    # The ramps' shape: the campaign's (the same physical ramps in every repeat) unless drawn on purpose.
    shape_seed = int(params.get("shape_seed", world.seed))
    dz = ramp_unevenness_profile(x, ramps, rms, (lo, hi), shape_seed)
    world.left_road = RoadSurface(g.with_z(g.z + dz[:, None]), mu=world.left_road._mu_spec)
    return {"rms_mm": rms * 1e3, "min_wavelength_mm": lo * 1e3, "max_wavelength_mm": hi * 1e3,
            "shape_seed": shape_seed, "ramps_m": [list(r) for r in ramps]}


def _effect_ramp_cross_slope(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """The hand-built ramp plates lean across by ``slope_mm_per_m`` (a shim under one side) about the
    road's centre line, where the pipeline models them level across: a step across where each meets its
    level neighbours, as a tilted plate laid against them has."""
    slope = float(params["slope_mm_per_m"]) * 1e-3
    if not (math.isfinite(slope) and 0 < abs(slope) < 0.1):
        raise ValueError(f"effect ramp_cross_slope: need 0 < |slope_mm_per_m| < 100, got {params!r}")
    ramps = _ramp_ranges(world, "ramp_cross_slope")
    g = world.left_road.grid
    x, y = g.x, g.y
    on_ramp = np.zeros(x.size, dtype=bool)
    for x0, x1 in ramps:
        on_ramp |= (x >= x0) & (x < x1)
    centre = 0.5 * (float(y[0]) + float(y[-1]))
    dz = np.where(on_ramp, slope, 0.0)[:, None] * (y - centre)[None, :]
    world.left_road = RoadSurface(g.with_z(g.z + dz), mu=world.left_road._mu_spec)
    return {"slope_mm_per_m": slope * 1e3, "rms_mm_per_m": abs(slope) * 1e3, "centre_y_m": centre,
            "ramps_m": [list(r) for r in ramps]}


def _effect_ramp_friction(world: MeasuredWorld, params: dict, rng: np.random.Generator) -> dict:
    """The painted ramp plates grip less (or more) than the paving and floor: one mu per surface."""
    mu_ramp = float(params["mu"])
    mu_rest = float(params.get("mu_elsewhere", DEFAULT_MU))
    if not all(math.isfinite(m) and 0 < m < 3 for m in (mu_ramp, mu_rest)):
        raise ValueError(f"effect ramp_friction: mu and mu_elsewhere must lie in (0, 3), got {params!r}")
    _ramp_ranges(world, "ramp_friction")
    segments = [{"name": s.name, "surface": s.surface, "x_start_m": s.x_start_m, "x_end_m": s.x_end_m}
                for s in world.segments]
    world.left_road = RoadSurface(world.left_road.grid, mu=mu_sections(segments, {RAMP_SURFACE: mu_ramp}, mu_rest))
    return {"mu": mu_ramp, "mu_elsewhere": mu_rest}


EFFECTS: dict[str, Callable] = {"wft_gain": _effect_wft_gain, "wft_lag": _effect_wft_lag,
                                "wft_crosstalk": _effect_wft_crosstalk, "tyre_calibration": _effect_tyre_calibration,
                                "tyre_enveloping": _effect_tyre_enveloping, "axle_mode": _effect_axle_mode,
                                "tyre_runout": _effect_tyre_runout,
                                "ramp_unevenness": _effect_ramp_unevenness, "ramp_friction": _effect_ramp_friction,
                                "ramp_cross_slope": _effect_ramp_cross_slope}


def apply_effects(world: MeasuredWorld, effects: list, rng: np.random.Generator) -> list[dict]:
    """Apply the configured effects to the world; return what each did (for truth/).

    Raises
    ------
    ValueError
        For an effect without a known ``name``, naming the known ones.
    """
    applied = []
    for k, e in enumerate(effects):
        name = e.get("name") if isinstance(e, dict) else None
        if name not in EFFECTS:
            raise ValueError(f"campaign.wft.effects[{k}]: unknown effect {name!r}; known: {sorted(EFFECTS)}")
        params = {key: v for key, v in e.items() if key != "name"}
        applied.append({"name": name, **EFFECTS[name](world, params, rng)})
    return applied


def _true_roads(cfg: dict, left_y_m: float, track_m: float) -> tuple[RoadSurface, RoadSurface, list]:
    site = build_site(cfg, int(cfg["seed"]))
    block = site[SECTION]
    if not isinstance(block, TrailerBlock):
        raise ValueError(f"section {SECTION} of the site is not a trailer block")
    step = float(cfg["wft"]["true_road_step_mm"]) * 1e-3
    x, y, z, _ = block.grid(step)
    left = RoadSurface(RoadGrid(z, step, step, float(x[0]), float(y[0]), None, {"section": SECTION, "truth": True}))
    # The floor continues beside the block: the same floor texture, along the right track.
    xf = np.arange(-_FLOOR_MARGIN_M + cfg["wft"]["start_x_m"], block.length_m + _FLOOR_MARGIN_M + step, step)
    yc = left_y_m - track_m
    yf = yc + np.arange(-_FLOOR_HALF_WIDTH_M, _FLOOR_HALF_WIDTH_M + 0.5 * step, step)
    zf = block.floor_texture.heights_grid(xf, yf, 2 * step)
    right = RoadSurface(RoadGrid(zf, step, step, float(xf[0]), float(yf[0]), None, {"surface": "floor", "truth": True}))
    return left, right, list(block.segments)


def measured_world(cfg: dict, repeat: int, brake: str = "free") -> tuple[MeasuredWorld, list[dict]]:
    """The world of one repeat with its effects applied."""
    w = cfg["wft"]
    rngs = _streams(int(cfg["seed"]), repeat, brake)
    trailer = TrailerParams.from_config(cfg["trailer"])
    tyre = TyreParams.from_config({**cfg.get("tyre", {}), "resolution": w["tyre_resolution"]})
    left_y = float(w["track_y_sd_mm"]) * 1e-3 * float(rngs["track"].standard_normal())
    left, right, segments = _true_roads(cfg, left_y, trailer.track_m)
    settings = SimulationSettings(output_rate_Hz=float(w["simulation_rate_Hz"]))
    world = MeasuredWorld(left, right, trailer, tyre, settings, WftSensorSpec.from_config(w["sensor"]), left_y,
                          segments, int(cfg["seed"]))
    # A run starts wherever the wheel happens to stand: a round tyre does not care, one out of round does
    # (and drawing it for every world keeps the encoder's start from telling whether a run-out is hidden).
    world.left_start_angle_rad = float(rngs["wheel_angle"].uniform(0.0, 2 * math.pi))
    applied = apply_effects(world, list(w.get("effects", [])), rngs["effects"])
    return world, applied


def record_run(cfg: dict, repeat: int, progress=None,
               brake: str = "free") -> tuple[pd.DataFrame, pd.DataFrame, MeasuredWorld, list, dict]:
    """Simulate and record one repeat: ``(log, true series, world, effects applied, simulation metadata)``.

    ``brake``: ``free`` (free rolling, the thesis's runs) or ``locked`` (both
    wheels locked, sliding: the skid run that shows the surfaces' friction).
    """
    w = cfg["wft"]
    world, applied = measured_world(cfg, repeat, brake)
    true_start, _ = _start_mark(cfg, repeat, brake)
    end = world.left_road.x_range[1] - float(w["end_margin_m"])
    series, meta = simulate_trailer(world.left_road, world.right_road, world.trailer, world.tyre, float(w["speed_kmh"]),
                                    world.settings, true_start, end, world.left_track_y_m, progress=progress,
                                    left_runout=world.left_runout, left_start_angle_rad=world.left_start_angle_rad,
                                    locked_wheels=brake == "locked")
    if not meta["stable"]:
        raise RuntimeError(f"the measured world's trailer run {run_id(cfg, repeat, brake)} failed: {meta['message']}")
    for f in world.true_processors:
        series = f(series)
    log = record(series, list(WHEELS), world.sensor, _streams(int(cfg["seed"]), repeat, brake)["sensor"])
    for f in world.log_processors:
        log = f(log)
    return log, series, world, applied, meta


def write_run(cfg: dict, repeat: int, out: Path, progress=None, brake: str = "free") -> None:
    """Simulate, record and write one repeat: the log and its truth record."""
    log, series, world, applied, meta = record_run(cfg, repeat, progress, brake)
    true_start, mark = _start_mark(cfg, repeat, brake)
    rid = run_id(cfg, repeat, brake)
    (out / WFT_DIR).mkdir(parents=True, exist_ok=True)
    write_wft_csv(log, out / log_file(cfg, repeat, brake))
    truth = out / TRUTH_DIR / WFT_DIR
    truth.mkdir(parents=True, exist_ok=True)
    series.to_parquet(truth / f"{rid}.parquet", index=False)
    (truth / f"{rid}.json").write_text(json.dumps({
        "run": rid, "brake": brake, "true_axle_start_x_m": true_start, "reported_start_mark_m": mark,
        "left_track_y_m": world.left_track_y_m, "left_start_angle_rad": world.left_start_angle_rad,
        "effects": applied,
        "simulation": {k: v for k, v in meta.items() if k not in ("vehicle_parameters", "tyre_parameters")},
        "trailer": dataclasses.asdict(world.trailer), "tyre": dataclasses.asdict(world.tyre),
    }, indent=2, sort_keys=True, default=float))
