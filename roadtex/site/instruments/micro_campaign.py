"""The micro-texture and friction campaign of the virtual site: scans, drag tests, rubber, thermal.

What the thesis measured on the bench, written as a real laboratory would
leave it (docs/campaign.md, "Micro-texture and friction measurements"):

* **laser scans** (:mod:`~roadtex.site.instruments.laser_scanner`): a strip of
  the concrete block along the drag line and a strip over two paving setts
  and their joint, ``micro/scans/<surface>.npz`` (``roadtex_scan_npz``);
* **drag tests** (:mod:`~roadtex.site.instruments.force_table`): the tread
  block dragged along the scanned strips at every displacement and speed,
  ``micro/force_table/<run>.csv`` (``force_table_csv``), with thermal frames
  of the block before and after each run, ``micro/thermal/<run>_{before,after}.png``
  (``lepton_png``);
* **hysteresis logs and imprints** (:mod:`~roadtex.site.instruments.rubber_rig`):
  ``micro/hysteresis/v<speed>mpm.csv`` (``hysteresis_csv``) and
  ``micro/imprints/d<d>mm.png`` (``imprint_png``);
* **thermal calibration** (:mod:`~roadtex.site.instruments.thermal_camera`): a
  glass of water cooling, imaged by the Lepton and the reference camera every
  ``calibration_interval_s``, ``micro/thermal/calibration.csv`` listing the
  frames with the reference camera's temperatures and times.

Ground truth goes to ``truth/micro/`` only.

The campaign is written in parts, each a separate generation job
(:func:`parts`): ``micro_scans``, ``micro_rubber``,
``micro_thermal_calibration`` and one ``micro_drag_<surface>`` per surface
with drag runs. A drag part prepares its surface once (the true texture at
``true_step_mm`` and a PSD per 1 mm station, about 20 s at the thesis's
0.02 mm) and then simulates every displacement and speed; at the full config
a part takes about 40 s, so there is no need to split it further. The
campaign's core part writes the manifest entries of every file the micro
parts write (:func:`manifest_entries`), which need only the config and the
site's geometry.

One Lepton unit (drawn from its own stream) takes both the calibration series
and the frames of the drag runs, so the calibration applies to the runs as it
would in the laboratory.

Seeds
-----
Every random draw comes from ``SeedSequence([seed, MICRO_STREAM, <stream>,
...keys])`` with a fixed stream number per kind of draw (:data:`STREAMS`) and
keys that name the measurement (surface, displacement in um, speed in mm/min,
repeat), never its position in a list: adding a displacement, a speed or a
new kind of measurement later leaves every existing file unchanged.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from roadtex.campaign.manifest import THERMAL_RUN_FRAMES, TRUTH_DIR
from roadtex.friction.force_table import TableOrigin
from roadtex.friction.thermal import FRAME_SHAPE
from roadtex.site.instruments import force_table as ft
from roadtex.site.instruments import laser_scanner as ls
from roadtex.site.instruments import rubber_rig as rr
from roadtex.site.instruments import thermal_camera as tc
from roadtex.site.sections import Section, build_site

#: Stream number of the micro campaign in the site's seed sequences (profilometer 1,
#: stereo 2 and trailer runs 7 are taken).
MICRO_STREAM = 11
#: Sub-streams of the micro campaign, one per kind of draw (fixed: never renumber).
STREAMS = {"scan": 1, "hysteresis": 2, "imprint": 3, "lepton_unit": 4, "reference_camera": 5,
           "calibration": 6, "drag": 7, "run_frames": 8}

MICRO_DIR = "micro"
SCAN_DIR = f"{MICRO_DIR}/scans"
FORCE_TABLE_DIR = f"{MICRO_DIR}/force_table"
HYSTERESIS_DIR = f"{MICRO_DIR}/hysteresis"
IMPRINT_DIR = f"{MICRO_DIR}/imprints"
THERMAL_DIR = f"{MICRO_DIR}/thermal"
CALIBRATION_CSV = f"{THERMAL_DIR}/calibration.csv"
#: Calibration frames, listed in the calibration CSV relative to its folder.
CALIBRATION_FRAME_DIR = "calibration"
TRUTH_MICRO = f"{TRUTH_DIR}/micro"

#: Surfaces of the micro campaign, in the order of their seed keys.
SURFACES = ft.SURFACES
#: The scan target of each surface (keys of :func:`laser_scanner.scan_targets`).
SCAN_TARGET_OF = {"concrete": "concrete_block", "paving": "paving_joint"}
FRAMES = THERMAL_RUN_FRAMES
PART_SCANS = "micro_scans"
PART_RUBBER = "micro_rubber"
PART_THERMAL_CALIBRATION = "micro_thermal_calibration"
PART_DRAG_PREFIX = "micro_drag_"

THERMAL_CALIBRATION_ID = "thermal_calibration"
CALIBRATION_COLUMNS = ("frame", "time_s", "reference_T_C")

MM = 1e-3
UM = 1e-6
#: Seed keys are whole numbers: displacements in um, speeds in mm/min.
_DISPLACEMENT_KEY_PER_M = 1e6
_SPEED_KEY_PER_M_MIN = 1e3
# Tolerance of "is a whole number" in labels (rounding of unit conversions).
_WHOLE_TOLERANCE = 1e-6
# Manifest lengths are rounded to 1 nm (9 decimals in m, 6 in mm, 3 in um): clean decimals,
# far below any resolution of the bench.
_DECIMALS_M = 9
_DECIMALS_MM = 6
_DECIMALS_UM = 3

# Config keys of each block of campaign.micro: (spec field, factor to SI or None as is).
_TREAD_BLOCK_KEYS = {"length_mm": ("block_length_m", MM), "width_mm": ("block_width_m", MM),
                     "height_mm": ("block_thickness_m", MM)}
_SCANNER_KEYS = {"step_mm": ("step_m", MM), "spot_diameter_um": ("spot_diameter_m", UM),
                 "height_resolution_um": ("height_resolution_m", UM), "noise_rms_um": ("noise_rms_m", UM),
                 "dropout_slope_deg": ("dropout_slope_deg", None),
                 "dropout_probability": ("dropout_probability", None), "supersample": ("supersample", None)}
_TARGET_KEYS = {"concrete_strip_length_mm": ("concrete_strip_length_m", MM),
                "concrete_strip_width_mm": ("concrete_strip_width_m", MM),
                "concrete_drag_line_y_mm": ("concrete_drag_line_y_m", MM),
                "paving_section": ("paving_section", None),
                "paving_strip_length_mm": ("paving_strip_length_m", MM),
                "paving_strip_width_mm": ("paving_strip_width_m", MM)}
_DRAG_KEYS = {"concrete_displacements_mm": ("concrete_displacements_m", MM),
              "paving_displacements_mm": ("paving_displacements_m", MM),
              "speeds_m_min": ("speeds_m_min", None), "repeats": ("repeats", None),
              "sample_rate_Hz": ("sample_rate_Hz", None), "true_step_mm": ("true_step_m", MM),
              "overrides": (None, None)}
_RIG_KEYS = {"speeds_m_min": ("speeds_m_min", None), "compression_mm": ("compression_m", MM),
             "amplitude_mm": ("amplitude_m", MM), "motion": ("motion", None), "n_cycles": ("n_cycles", None),
             "sample_rate_Hz": ("sample_rate_Hz", None)}
_IMPRINT_KEYS = {"displacements_mm": ("displacements_m", MM), "scale_line_length_mm": ("scale_line_length_m", MM)}
_THERMAL_KEYS = {"calibration_interval_s": ("interval_s", None), "calibration_duration_s": ("duration_s", None),
                 "water_start_C": ("water_start_C", None), "reference_accuracy_C": ("accuracy_C", None)}
_TOP_KEYS = ("enabled", "ambient_C", "tread_block", "laser_scanner", "scan_targets", "drag", "rubber_rig",
             "imprints", "thermal", "effects")
#: Physical effects of the bench's measured world (``campaign.micro.effects``): per effect, its
#: parameters as (DragTestSpec field, factor to SI or None), and the parameters it requires.
MICRO_EFFECTS = {
    "rubber_warmup": ({"deficit_K": ("warmup_deficit_K", None), "length_mm": ("warmup_length_m", MM)},
                      ("deficit_K",)),
    "rubber_tg": ({"tg_C": ("rubber_Tg_C", None)}, ("tg_C",)),
    "adhesion": ({"mu": ("adhesion_mu", None), "log10_peak_speed_m_s": ("adhesion_log10_peak_m_s", None),
                  "width_decades": ("adhesion_width_decades", None)}, ("mu",)),
    "partial_contact": ({"edge_drop_mm": ("edge_drop_m", MM)}, ("edge_drop_mm",)),
}


# ---------------------------------------------------------------------------
# the config
# ---------------------------------------------------------------------------


def _scaled(value, factor):
    if factor is None or value is None:
        return tuple(value) if isinstance(value, list) else value
    if isinstance(value, (list, tuple)):
        return tuple(float(v) * factor for v in value)
    return float(value) * factor


def _convert(block, table: dict, what: str) -> dict:
    """Spec keyword arguments from a config block; unknown keys raise naming them."""
    block = {} if block is None else block
    if not isinstance(block, dict):
        raise TypeError(f"campaign.micro.{what} must be a mapping, got {type(block).__name__}")
    unknown = sorted(set(block) - set(table))
    if unknown:
        raise ValueError(f"unknown key campaign.micro.{what}.{unknown[0]}; known: {sorted(table)}")
    return {table[k][0]: _scaled(v, table[k][1]) for k, v in block.items() if table[k][0] is not None}


def micro_config(cfg: dict) -> dict:
    """The ``micro`` block of a campaign config (empty when absent)."""
    micro = cfg.get("micro") or {}
    if not isinstance(micro, dict):
        raise TypeError(f"campaign.micro must be a mapping, got {type(micro).__name__}")
    unknown = sorted(set(micro) - set(_TOP_KEYS))
    if unknown:
        raise ValueError(f"unknown key campaign.micro.{unknown[0]}; known: {sorted(_TOP_KEYS)}")
    return micro


def effect_values(effects) -> dict:
    """DragTestSpec fields of the configured micro effects (``campaign.micro.effects``).

    Raises
    ------
    ValueError
        Naming the effect entry: an unknown effect or parameter, a missing
        required parameter, a non-numeric value or an effect listed twice.
    """
    if effects is None:
        return {}
    if not isinstance(effects, list):
        raise ValueError(f"campaign.micro.effects must be a list, got {type(effects).__name__}")
    out, seen = {}, set()
    for k, e in enumerate(effects):
        where = f"campaign.micro.effects[{k}]"
        if not isinstance(e, dict) or "name" not in e:
            raise ValueError(f"{where} must be a mapping with a name; known effects: {sorted(MICRO_EFFECTS)}")
        name = e["name"]
        if name not in MICRO_EFFECTS:
            raise ValueError(f"{where}: unknown effect {name!r}; known: {sorted(MICRO_EFFECTS)}")
        if name in seen:
            raise ValueError(f"{where}: effect {name!r} is listed twice")
        seen.add(name)
        keys, required = MICRO_EFFECTS[name]
        unknown = sorted(set(e) - set(keys) - {"name"})
        if unknown:
            raise ValueError(f"{where} ({name}): unknown parameter {unknown[0]!r}; known: {sorted(keys)}")
        missing = [r for r in required if r not in e]
        if missing:
            raise ValueError(f"{where} ({name}): parameter {missing[0]!r} is required")
        for key, value in e.items():
            if key == "name":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{where} ({name}): {key} must be a number, got {value!r}")
            field, factor = keys[key]
            out[field] = float(value) * (factor or 1.0)
    return out


def enabled(cfg: dict) -> bool:
    """Whether the campaign config asks for the micro campaign (``micro.enabled``)."""
    return bool(micro_config(cfg).get("enabled", False))


@dataclasses.dataclass(frozen=True)
class MicroCampaignSpec:
    """Every instrument and set-up of the micro campaign, in SI units.

    Keys missing from ``campaign.micro`` take the defaults of the instrument
    modules (the thesis's design; the config schema states them).

    Attributes
    ----------
    seed : int
        The campaign's master seed.
    scanner : LaserScannerSpec
    targets : ScanTargetsSpec
        The scanned strips; the drag lines run along them.
    drag : DragTestSpec
        Drag tests (surfaces, displacements, speeds, repeats, true surface).
    rig : RubberRigSpec
        Hysteresis test and imprints (the same tread block as the drag tests).
    photo : ImprintPhotoSpec
    imprint_displacements_m : tuple of float
        Displacements of the imprints (default: every drag displacement).
    lepton : LeptonSpec
    reference : ReferenceCameraSpec
    calibration : CalibrationSetup
    scene : TreadBlockScene
        The tread block in the frames of the drag runs.
    """

    seed: int
    scanner: ls.LaserScannerSpec
    targets: ls.ScanTargetsSpec
    drag: ft.DragTestSpec
    rig: rr.RubberRigSpec
    photo: rr.ImprintPhotoSpec
    imprint_displacements_m: tuple
    lepton: tc.LeptonSpec
    reference: tc.ReferenceCameraSpec
    calibration: tc.CalibrationSetup
    scene: tc.TreadBlockScene

    @classmethod
    def from_config(cls, cfg: dict) -> MicroCampaignSpec:
        """From a campaign config (the ``campaign`` block with ``seed``).

        Raises
        ------
        ValueError
            Naming an unknown or conflicting key, or a bad value.
        """
        micro = micro_config(cfg)
        # One room for everything: the rubber, the water glass and the camera's surroundings.
        ambient_C = float(micro.get("ambient_C", ft.DragTestSpec.ambient_C))
        block = _convert(micro.get("tread_block"), _TREAD_BLOCK_KEYS, "tread_block")
        scanner = ls.LaserScannerSpec.from_config(_convert(micro.get("laser_scanner"), _SCANNER_KEYS, "laser_scanner"))
        targets = ls.ScanTargetsSpec.from_config(_convert(micro.get("scan_targets"), _TARGET_KEYS, "scan_targets"))
        drag_cfg = micro.get("drag") or {}
        drag_values = _convert(drag_cfg, _DRAG_KEYS, "drag")
        overrides = dict(drag_cfg.get("overrides") or {})
        effects = effect_values(micro.get("effects"))
        own = set(drag_values) | set(block) | set(effects) | {"scan_targets", "ambient_C"}
        clash = sorted(own & set(overrides))
        if clash:
            raise ValueError(f"campaign.micro.drag.overrides.{clash[0]} is set by its own campaign.micro key "
                             "or effect; set it there")
        drag = ft.DragTestSpec.from_config({**overrides, **drag_values, **block, **effects, "scan_targets": targets,
                                            "ambient_C": ambient_C})
        rig = rr.RubberRigSpec(**_convert(micro.get("rubber_rig"), _RIG_KEYS, "rubber_rig"), **block)
        imprints = _convert(micro.get("imprints"), _IMPRINT_KEYS, "imprints")
        photo = rr.ImprintPhotoSpec(**{k: v for k, v in imprints.items() if k != "displacements_m"})
        d_imprint = imprints.get("displacements_m")
        if d_imprint is None:
            d_imprint = tuple(sorted(set(drag.concrete_displacements_m) | set(drag.paving_displacements_m)))
        thermal = _convert(micro.get("thermal"), _THERMAL_KEYS, "thermal")
        reference = tc.ReferenceCameraSpec(**{k: v for k, v in thermal.items() if k == "accuracy_C"})
        calibration = tc.CalibrationSetup(ambient_C=ambient_C,
                                          **{k: v for k, v in thermal.items() if k != "accuracy_C"})
        scene = tc.TreadBlockScene(background_T_C=ambient_C, ambient_C=ambient_C)
        return cls(int(cfg["seed"]), scanner, targets, drag, rig, photo, tuple(float(d) for d in d_imprint),
                   tc.LeptonSpec(), reference, calibration, scene)

    def runs(self, surface: str | None = None) -> list[ft.DragRun]:
        """The drag runs (of one surface, or all), in :func:`force_table.drag_runs` order."""
        return [r for r in ft.drag_runs(self.drag) if surface is None or r.surface == surface]


# ---------------------------------------------------------------------------
# names, files and parts
# ---------------------------------------------------------------------------


def _is_whole(value: float) -> bool:
    return abs(value - round(value)) < _WHOLE_TOLERANCE * max(1.0, abs(value))


def _label(value: float) -> str:
    """File-name label of a number: 2 -> "2", 1.5 -> "1p5" (as the drag run ids)."""
    return str(int(round(value))) if _is_whole(value) else f"{value:g}".replace(".", "p")


def speed_label(speed_m_min: float) -> str:
    """Speed label of file names and ids: 1 -> "01", 12 -> "12", 1.5 -> "1p5" (as the drag run ids)."""
    return f"{int(round(speed_m_min)):02d}" if _is_whole(speed_m_min) else _label(speed_m_min)


def scan_id(surface: str) -> str:
    return f"scan_{surface}"


def scan_file(surface: str) -> str:
    return f"{SCAN_DIR}/{surface}.npz"


def drag_id(run: ft.DragRun) -> str:
    return f"drag_{run.run_id}"


def force_log_file(run: ft.DragRun) -> str:
    return f"{FORCE_TABLE_DIR}/{run.run_id}.csv"


def frame_file(run: ft.DragRun, frame: str) -> str:
    return f"{THERMAL_DIR}/{run.run_id}_{frame}.png"


def frame_id(run: ft.DragRun, frame: str) -> str:
    return f"thermal_{run.run_id}_{frame}"


def hysteresis_file(speed_m_min: float) -> str:
    return f"{HYSTERESIS_DIR}/v{speed_label(speed_m_min)}mpm.csv"


def imprint_file(displacement_m: float) -> str:
    return f"{IMPRINT_DIR}/d{_label(displacement_m / MM)}mm.png"


def calibration_frame(index: int) -> str:
    """A calibration frame, relative to the calibration CSV's folder."""
    return f"{CALIBRATION_FRAME_DIR}/frame_{index:03d}.png"


def run_truth_files(run: ft.DragRun) -> list[str]:
    return [f"{TRUTH_MICRO}/force_table/{run.run_id}.csv", f"{TRUTH_MICRO}/force_table/{run.run_id}.json"]


def drag_surfaces(spec: MicroCampaignSpec) -> list[str]:
    """Surfaces with at least one drag run."""
    return [s for s in SURFACES if spec.runs(s)]


def parts(cfg: dict) -> list[str]:
    """The micro campaign's parts (none unless ``micro.enabled``)."""
    if not enabled(cfg):
        return []
    spec = MicroCampaignSpec.from_config(cfg)
    return ([PART_SCANS, PART_RUBBER, PART_THERMAL_CALIBRATION]
            + [f"{PART_DRAG_PREFIX}{s}" for s in drag_surfaces(spec)])


def _part_spec(cfg: dict, part: str) -> MicroCampaignSpec:
    """The campaign's spec, after checking that ``part`` is one of :func:`parts`."""
    if part not in parts(cfg):
        raise ValueError(f"unknown micro campaign part {part!r}; parts are {parts(cfg)}")
    return MicroCampaignSpec.from_config(cfg)


def part_files(cfg: dict, part: str) -> list[str]:
    """Relative paths of the files a part writes; the calibration frames excepted (the
    calibration CSV lists them).

    Raises
    ------
    ValueError
        For a part that is not one of :func:`parts`.
    """
    spec = _part_spec(cfg, part)
    if part == PART_SCANS:
        return [scan_file(s) for s in SURFACES] + [f"{TRUTH_MICRO}/scans/{s}.json" for s in SURFACES]
    if part == PART_RUBBER:
        return ([hysteresis_file(v) for v in spec.rig.speeds_m_min]
                + [imprint_file(d) for d in spec.imprint_displacements_m] + [f"{TRUTH_MICRO}/rubber.json"])
    if part == PART_THERMAL_CALIBRATION:
        return [CALIBRATION_CSV, f"{TRUTH_MICRO}/thermal/calibration.json"]
    files = []
    for run in spec.runs(part.removeprefix(PART_DRAG_PREFIX)):
        files += [force_log_file(run), *(frame_file(run, f) for f in FRAMES), *run_truth_files(run)]
    return files


# ---------------------------------------------------------------------------
# seeds
# ---------------------------------------------------------------------------


def _rng(seed: int, stream: str, *keys: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), MICRO_STREAM, STREAMS[stream], *keys]))


def _displacement_key(displacement_m: float) -> int:
    return int(round(displacement_m * _DISPLACEMENT_KEY_PER_M))


def _speed_key(speed_m_min: float) -> int:
    return int(round(speed_m_min * _SPEED_KEY_PER_M_MIN))


def _run_keys(run: ft.DragRun) -> tuple[int, ...]:
    """Seed keys naming a run: surface, displacement (um), speed (mm/min), repeat."""
    return (SURFACES.index(run.surface), _displacement_key(run.displacement_m), _speed_key(run.speed_m_min),
            int(run.repeat))


def _check_unique_keys(spec: MicroCampaignSpec) -> None:
    # Keys are rounded to um and mm/min: two runs closer than that would share their draws.
    keys = [_run_keys(r) for r in spec.runs()]
    speeds = [_speed_key(v) for v in spec.rig.speeds_m_min]
    imprints = [_displacement_key(d) for d in spec.imprint_displacements_m]
    for what, values in (("drag runs", keys), ("rubber_rig.speeds_m_min", speeds),
                         ("imprints.displacements_mm", imprints)):
        if len(set(values)) != len(values):
            raise ValueError(f"campaign.micro: {what} must differ by at least 1 um or 1 mm/min")


def lepton_camera(spec: MicroCampaignSpec) -> tc.LeptonCamera:
    """The campaign's Lepton unit (the same in the calibration and in every run)."""
    return tc.make_lepton(_rng(spec.seed, "lepton_unit"), spec.lepton)


# ---------------------------------------------------------------------------
# manifest entries (written by the core part)
# ---------------------------------------------------------------------------


def _mm(value_m: float) -> float:
    return round(value_m / MM, _DECIMALS_MM)


def _um(value_m: float) -> float:
    return round(value_m / UM, _DECIMALS_UM)


def _m(value_m: float) -> float:
    return round(float(value_m), _DECIMALS_M)


def _block_metadata(spec: MicroCampaignSpec) -> dict:
    return {"block_length_mm": _mm(spec.drag.block_length_m), "block_width_mm": _mm(spec.drag.block_width_m),
            "block_height_mm": _mm(spec.drag.block_thickness_m)}


def scan_entry(spec: MicroCampaignSpec, surface: str, target: ls.ScanTarget) -> dict:
    step_mm = _mm(spec.scanner.step_m)
    return {
        "id": scan_id(surface), "instrument": "laser_scanner", "section": target.section,
        "file": scan_file(surface), "format": "roadtex_scan_npz", "units": {"length": "m", "height": "m"},
        "dx_mm": step_mm, "dy_mm": step_mm,
        "metadata": {
            "surface": surface, "model": ls.INSTRUMENT_MODEL,
            "spot_diameter_um": _um(spec.scanner.spot_diameter_m),
            "height_resolution_um": _um(spec.scanner.height_resolution_m),
            "target": {"x0_m": _m(target.x0_m), "y0_m": _m(target.y0_m), "length_m": _m(target.length_m),
                       "width_m": _m(target.width_m)},
            "description": target.description,
        },
    }


def _origin_metadata(o: TableOrigin) -> dict:
    return {"x_m": _m(o.x_m), "y_m": _m(o.y_m), "depth_mm": _mm(o.depth_m), "yaw_deg": float(o.yaw_deg)}


def nominal_table_origin(drag: ft.DragTestSpec, line: ft.DragLine) -> TableOrigin:
    """Where the table's moments are about, as a lab states it: the middle of the drag line at the
    table's depth, the nominal mounting (the table's small yaw, an instrument imperfection, is not
    declared)."""
    return TableOrigin(0.5 * (line.x_start_m + line.x_end_m), line.y_m, drag.table_depth_m, 0.0)


def drag_entry(spec: MicroCampaignSpec, run: ft.DragRun, line: ft.DragLine) -> dict:
    return {
        "id": drag_id(run), "instrument": "force_table", "section": line.section,
        "file": force_log_file(run), "format": "force_table_csv",
        "units": {"length": "m", "force": "N", "moment": "N m", "time": "s"},
        "metadata": {
            "surface": run.surface, "scan": scan_id(run.surface), "displacement_mm": _mm(run.displacement_m),
            "speed_m_min": float(run.speed_m_min), "repeat": int(run.repeat),
            "sample_rate_Hz": float(spec.drag.sample_rate_Hz), **_block_metadata(spec),
            "drag_line": {"x_start_m": _m(line.x_start_m), "x_end_m": _m(line.x_end_m), "y_m": _m(line.y_m)},
            "ambient_C": float(spec.drag.ambient_C), "dwell_s": float(spec.drag.dwell_s),
            "table_origin": _origin_metadata(nominal_table_origin(spec.drag, line)),
            "model": "roadtex virtual six-component force table under a CNC tool holder",
        },
    }


def _block_region_px(scene: tc.TreadBlockScene) -> dict:
    # As tread_block_frames places the block: centred in the frame.
    return {"row0": (FRAME_SHAPE[0] - scene.block_rows) // 2, "col0": (FRAME_SHAPE[1] - scene.block_cols) // 2,
            "rows": scene.block_rows, "cols": scene.block_cols}


def frame_entry(spec: MicroCampaignSpec, run: ft.DragRun, line: ft.DragLine, frame: str) -> dict:
    metadata = {"run": drag_id(run), "frame": frame, "calibration": THERMAL_CALIBRATION_ID,
                "block_region_px": _block_region_px(spec.scene)}
    if frame == "after":
        metadata["delay_after_stop_s"] = float(spec.drag.camera_delay_s)
    return {
        "id": frame_id(run, frame), "instrument": "thermal_camera", "role": "run", "section": line.section,
        "file": frame_file(run, frame), "format": "lepton_png", "units": {"temperature": "C", "time": "s"},
        "metadata": metadata,
    }


def hysteresis_entry(spec: MicroCampaignSpec, speed_m_min: float) -> dict:
    rig = spec.rig
    return {
        "id": f"hysteresis_v{speed_label(speed_m_min)}mpm", "instrument": "rubber_rig",
        "file": hysteresis_file(speed_m_min), "format": "hysteresis_csv",
        "units": {"length": "m", "force": "N", "time": "s"},
        "metadata": {"speed_m_min": float(speed_m_min), "sample_rate_Hz": float(rig.sample_rate_Hz),
                     "amplitude_mm": _mm(rig.amplitude_m), "compression_mm": _mm(rig.compression_m),
                     "motion": rig.motion, "n_cycles": int(rig.n_cycles), **_block_metadata(spec),
                     "counterface": "concrete_block"},
    }


def imprint_entry(spec: MicroCampaignSpec, displacement_m: float) -> dict:
    return {
        "id": f"imprint_d{_label(displacement_m / MM)}mm", "instrument": "imprint_camera",
        "file": imprint_file(displacement_m), "format": "imprint_png", "units": {"length": "m"},
        "metadata": {"displacement_mm": _mm(displacement_m),
                     "scale_line_length_mm": _mm(spec.photo.scale_line_length_m),
                     "block_length_mm": _mm(spec.rig.block_length_m), "block_width_mm": _mm(spec.rig.block_width_m),
                     "model": "phone photograph of the painted block's imprint on paper, scale line drawn above"},
    }


def _glass_region_px(setup: tc.CalibrationSetup) -> dict:
    # As calibration_series averages: the glass centred in the frame, a rim left out.
    return {"centre_row": (FRAME_SHAPE[0] - 1) / 2, "centre_col": (FRAME_SHAPE[1] - 1) / 2,
            "radius": float(setup.glass_radius_px - tc.MASK_INSET_PX)}


def calibration_entry(spec: MicroCampaignSpec) -> dict:
    return {
        "id": THERMAL_CALIBRATION_ID, "instrument": "thermal_camera", "role": "calibration",
        "file": CALIBRATION_CSV, "format": "thermal_calibration_csv", "units": {"temperature": "C", "time": "s"},
        "metadata": {
            "camera": "FLIR Lepton 2.x (virtual), raw 14-bit counts, AGC off",
            "reference_camera": "FLIR ThermaCAM (virtual)",
            "reference_accuracy_C": float(spec.reference.accuracy_C),
            "reference_emissivity": float(spec.reference.emissivity_setting),
            "interval_s": float(spec.calibration.interval_s), "ambient_C": float(spec.calibration.ambient_C),
            "target": "glass of hot water cooling to room temperature",
            "region_px": _glass_region_px(spec.calibration),
        },
    }


def manifest_entries(cfg: dict, site: dict[str, Section] | None = None) -> list[dict]:
    """The manifest records of every file the micro parts write ([] unless enabled).

    Parameters
    ----------
    cfg : dict
        The campaign config.
    site : dict, optional
        The built site (built from ``cfg`` when not given).
    """
    if not enabled(cfg):
        return []
    spec = MicroCampaignSpec.from_config(cfg)
    _check_unique_keys(spec)
    site = build_site(cfg, spec.seed) if site is None else site
    targets = ls.scan_targets(site, spec.targets)
    lines = ft.drag_lines(site, spec.drag)
    entries = [scan_entry(spec, s, targets[SCAN_TARGET_OF[s]]) for s in SURFACES]
    entries += [hysteresis_entry(spec, v) for v in spec.rig.speeds_m_min]
    entries += [imprint_entry(spec, d) for d in spec.imprint_displacements_m]
    entries.append(calibration_entry(spec))
    for run in spec.runs():
        line = lines[run.surface]
        entries.append(drag_entry(spec, run, line))
        entries += [frame_entry(spec, run, line, f) for f in FRAMES]
    return entries


# ---------------------------------------------------------------------------
# writers of the parts
# ---------------------------------------------------------------------------


def _write_json(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, sort_keys=True, default=float))


def _asdict(spec) -> dict:
    return json.loads(json.dumps(dataclasses.asdict(spec), default=float))


def write_scans(spec: MicroCampaignSpec, site: dict[str, Section], out: Path) -> None:
    """Both laser scans and their truth records."""
    targets = ls.scan_targets(site, spec.targets)
    for surface in SURFACES:
        target = targets[SCAN_TARGET_OF[surface]]
        x, y, z = ls.scan_target(site[target.section], target, spec.scanner,
                                 _rng(spec.seed, "scan", SURFACES.index(surface)))
        ls.write_scan_npz(out / scan_file(surface), x, y, z, spec.scanner, target.section, target,
                          {"surface": surface, "scan_id": scan_id(surface)})
        _write_json(out / TRUTH_MICRO / "scans" / f"{surface}.json", {
            "scan": scan_id(surface), "surface": surface, "target": target.as_dict(),
            "shape": list(z.shape), "dropout_fraction": float(np.isnan(z).mean()),
            "scanner": _asdict(spec.scanner),
            "seed": [spec.seed, MICRO_STREAM, STREAMS["scan"], SURFACES.index(surface)],
        })


def write_rubber(spec: MicroCampaignSpec, out: Path) -> None:
    """Hysteresis logs at every speed, imprints at every displacement, and their truth."""
    rig = spec.rig
    hysteresis = {}
    for v in rig.speeds_m_min:
        log = rr.hysteresis_log(rig, v, _rng(spec.seed, "hysteresis", _speed_key(v)))
        rr.write_hysteresis_csv(log, out / hysteresis_file(v))
        hysteresis[hysteresis_file(v)] = {"speed_m_min": v,
                                          **rig.effective_damping_N_s_m(v * rr.M_MIN_TO_M_S)}
    imprints = {}
    for d in spec.imprint_displacements_m:
        image, truth = rr.imprint_photo(rig, d, _rng(spec.seed, "imprint", _displacement_key(d)), spec.photo)
        rr.write_imprint_png(image, out / imprint_file(d))
        imprints[imprint_file(d)] = {"displacement_m": d, **truth}
    _write_json(out / TRUTH_MICRO / "rubber.json", {
        "hysteresis": hysteresis, "imprints": imprints, "rig": _asdict(rig), "photo": _asdict(spec.photo),
        "shear_factor_m": rig.shear_factor_m,
    })


def write_thermal_calibration(spec: MicroCampaignSpec, out: Path) -> None:
    """The water-glass series: Lepton frames, the CSV with the reference camera, the truth."""
    lepton = lepton_camera(spec)
    reference = tc.make_reference_camera(_rng(spec.seed, "reference_camera"), spec.reference)
    series = tc.calibration_series(lepton, reference, _rng(spec.seed, "calibration"), spec.calibration)
    csv = out / CALIBRATION_CSV
    csv.parent.mkdir(parents=True, exist_ok=True)
    rows = [",".join(CALIBRATION_COLUMNS)]
    for k, frame in enumerate(series.frames):
        tc.write_lepton_frame(csv.parent / calibration_frame(k), frame)
        # Times to the millisecond and temperatures to 0.1 mK: below the clock and the noise.
        rows.append(f"{calibration_frame(k)},{series.time_s[k]:.3f},{series.reference_T_C[k]:.4f}")
    csv.write_text("\n".join(rows) + "\n")
    _write_json(out / TRUTH_MICRO / "thermal" / "calibration.json", {
        "time_s": series.time_s.tolist(), "water_T_C": series.water_T_C.tolist(),
        "lepton_region_mean_counts": series.lepton_counts.tolist(),
        "reference_bias_C": series.reference_bias_C,
        "lepton": {"offset_counts": lepton.offset_counts, "gain_counts_per_W_m2_sr": lepton.gain_counts_per_W_m2_sr,
                   "kappa": lepton.kappa, "noise_counts": lepton.noise_counts, "spec": _asdict(spec.lepton)},
        "reference_camera": _asdict(spec.reference), "setup": _asdict(spec.calibration),
    })


def write_drag_surface(spec: MicroCampaignSpec, site: dict[str, Section], surface: str, out: Path,
                       progress=None) -> None:
    """Every drag run of a surface: force logs, before/after frames and truth records.

    Parameters
    ----------
    progress : callable, optional
        ``progress(message)`` after the surface is prepared and after each run.
    """
    runs = spec.runs(surface)
    if not runs:
        raise ValueError(f"campaign.micro has no drag runs on the {surface}")
    line = ft.drag_lines(site, spec.drag)[surface]
    prepared = ft.DragSurface.prepare(site[line.section], line, spec.drag)
    if progress:
        progress(f"{surface}: surface prepared ({line.n_stations} stations)")
    lepton = lepton_camera(spec)
    loads: dict[float, ft.LoadedDrag] = {}
    for k, run in enumerate(runs, 1):
        if run.displacement_m not in loads:
            loads[run.displacement_m] = prepared.loaded(run.displacement_m)
        result = ft.simulate_drag(loads[run.displacement_m], run.speed_m_min, _rng(spec.seed, "drag", *_run_keys(run)))
        ft.write_force_log(result.log, out / force_log_file(run))
        frames = tc.tread_block_frames(lepton, result.T_before_C, result.T_after_C,
                                       _rng(spec.seed, "run_frames", *_run_keys(run)), spec.scene)
        for name, counts in (("before", frames.before), ("after", frames.after)):
            tc.write_lepton_frame(out / frame_file(run, name), counts)
        truth_csv, truth_json = run_truth_files(run)
        ft.write_drag_truth(result.truth, out / truth_csv)
        _write_json(out / truth_json, {
            "run": drag_id(run), "run_id": run.run_id, "info": result.info,
            "T_before_C": result.T_before_C, "T_after_C": result.T_after_C,
            "effects": {f: getattr(spec.drag, f) for keys, _ in MICRO_EFFECTS.values() for f, _ in keys.values()},
            "thermal": {"true_mean_before_C": frames.true_mean_before_C,
                        "true_mean_after_C": frames.true_mean_after_C},
            "drag_line": {"section": line.section, "x_start_m": line.x_start_m, "x_end_m": line.x_end_m,
                          "y_m": line.y_m, "counterface": line.counterface},
            "seed": {"drag": [spec.seed, MICRO_STREAM, STREAMS["drag"], *_run_keys(run)],
                     "frames": [spec.seed, MICRO_STREAM, STREAMS["run_frames"], *_run_keys(run)]},
        })
        if progress:
            progress(f"{run.run_id} written (run {k} of {len(runs)}, {100 * k / len(runs):.0f} %)")


def write_part(cfg: dict, part: str, out: Path, progress=None) -> None:
    """Write one micro part (see :func:`parts`) into ``out``.

    Raises
    ------
    ValueError
        For a part that is not one of :func:`parts`.
    """
    spec = _part_spec(cfg, part)
    _check_unique_keys(spec)
    if part == PART_RUBBER:
        write_rubber(spec, out)
    elif part == PART_THERMAL_CALIBRATION:
        write_thermal_calibration(spec, out)
    else:
        site = build_site(cfg, spec.seed)
        if part == PART_SCANS:
            write_scans(spec, site, out)
        else:
            write_drag_surface(spec, site, part.removeprefix(PART_DRAG_PREFIX), out, progress)
