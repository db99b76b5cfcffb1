"""Generate a campaign from the virtual test site.

Layout written (see docs/campaign.md)::

    campaign.yaml                       manifest: files, instruments, units, sections
    profilometer/<section>.crg          road scans (OpenCRG KRBI, metres)
    stereo/calibration/pairs.csv, *.png calibration views of the stereo rig
    stereo/<section>/pairs.csv, *.png   road image pairs with odometry
    truth/site.json                     the generating config, seed and derived facts
    truth/effects.yaml                  the measured world's configured physical effects
    truth/surfaces/<section>.npz        noise-free heights at the scan step (roadtex NPZ)
    truth/surfaces/<section>_labels.npy surface labels (see roadtex.site.sections.LABELS)
    truth/setts_<section>.csv           the sett layout of paving sections
    truth/stereo/rig.json               true cameras and extrinsics
    truth/stereo/<section>_poses.csv    true rig poses of each road pair
    wft/trailer_<v>kmh_r<k>.csv         wheel-force-transducer logs of the towed trailer runs
    wft/trailer_<v>kmh_locked_r<k>.csv  the same with both wheels locked (skid runs)
    truth/wft/<run>.parquet, .json      their true signals, start, track and effects
    micro/...                           the micro campaign when ``micro.enabled`` (laser scans, drag
    truth/micro/...                     tests, hysteresis, imprints, thermal; see
                                        roadtex/site/instruments/micro_campaign.py)

The campaign is written in parts (``core``, ``stereo_calibration``, one
``stereo_<section>`` per stereo run, one ``wft_<k>`` per trailer run (``wft_locked_<k>`` per locked-wheel run) and the
``micro_*`` parts of :func:`micro_campaign.parts`) so a workflow can generate them as
parallel jobs; :func:`generate_campaign` writes them all.

Everything is a deterministic function of the config and its seed. Files are
written into a temporary folder first and moved into place at the end, so a
failed generation leaves no partial campaign.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import yaml

import roadtex
from roadtex.campaign.manifest import MANIFEST, TRUTH_DIR, write_manifest
from roadtex.site.instruments import micro_campaign, trailer_runs
from roadtex.site.instruments import stereo_acquisition as stereo
from roadtex.site.instruments.profilometer import ProfilometerSpec, scan
from roadtex.site.sections import LABELS, TrailerBlock, build_site
from roadtex.surface.crg import write_crg
from roadtex.surface.grid import RoadGrid, save_npz

#: The configured effects, under truth/ (:func:`configured_effects`).
EFFECTS_FILE = "effects.yaml"


SITE_SECTIONS = ("qc_track", "trailer_block", "concrete_block")


def truth_sections(cfg: dict) -> list[str]:
    """Sections whose true surface is written: those any instrument measures."""
    wanted = set(cfg["profilometer"]["sections"]) | set(cfg["stereo_rig"]["sections"])
    return [s for s in SITE_SECTIONS if s in wanted]


def parts(cfg: dict) -> list[str]:
    """Names of the campaign's parts, each a separate generation job."""
    stereo = list(cfg["stereo_rig"]["sections"])
    return (["core"] + (["stereo_calibration"] + [f"stereo_{s}" for s in stereo] if stereo else [])
            + [f"wft_{k}" for k in trailer_runs.repeats(cfg)]
            + [f"wft_locked_{k}" for k in trailer_runs.repeats(cfg, "locked")] + micro_campaign.parts(cfg))


def _wft_part(part: str) -> tuple[str, int]:
    """``(brake, repeat)`` of a trailer-run part: ``wft_<k>`` (free rolling) or ``wft_locked_<k>``."""
    rest = part.removeprefix("wft_")
    if rest.startswith("locked_"):
        return "locked", int(rest.removeprefix("locked_"))
    return "free", int(rest)


def campaign_files(cfg: dict, part: str | None = None) -> list[str]:
    """Relative paths of the files a part writes (all parts when None); the stereo images and
    the thermal calibration frames excepted, they are listed in the part's pairs.csv or
    calibration.csv."""
    if part is None:
        return [f for p in parts(cfg) for f in campaign_files(cfg, p)]
    if part == "core":
        files = [MANIFEST, f"{TRUTH_DIR}/site.json", f"{TRUTH_DIR}/{EFFECTS_FILE}"]
        for s in cfg["profilometer"]["sections"]:
            files.append(f"profilometer/{s}.crg")
        for s in truth_sections(cfg):
            files += [f"{TRUTH_DIR}/surfaces/{s}.npz", f"{TRUTH_DIR}/surfaces/{s}_labels.npy"]
        return files
    if part == "stereo_calibration":
        files = [f"{stereo.CALIBRATION_DIR}/pairs.csv", f"{TRUTH_DIR}/stereo/rig.json"]
        if cfg["stereo_rig"]["flatness"]["views"] > 0:
            files += [f"{stereo.FLATNESS_DIR}/pairs.csv", f"{TRUTH_DIR}/stereo/flatness_plate.json"]
        return files
    if part.startswith("micro_"):
        return micro_campaign.part_files(cfg, part)
    if part.startswith("wft_"):
        brake, k = _wft_part(part)
        return [trailer_runs.log_file(cfg, k, brake), *trailer_runs.truth_files(cfg, k, brake)]
    section = part.removeprefix("stereo_")
    return [f"{stereo.stereo_dir(section)}/pairs.csv", f"{TRUTH_DIR}/stereo/{section}_poses.csv"]


def _write_core(cfg: dict, out: Path) -> None:
    seed = int(cfg["seed"])
    site = build_site(cfg, seed)
    prof_cfg = cfg["profilometer"]
    spec = ProfilometerSpec(prof_cfg["dx_mm"] * 1e-3, prof_cfg["noise_rms_mm"] * 1e-3,
                            prof_cfg["dropout_slope_deg"], prof_cfg["dropout_probability"])
    rng_scan = dict(zip(prof_cfg["sections"], np.random.SeedSequence([seed, 1]).spawn(len(prof_cfg["sections"]))))
    (out / "profilometer").mkdir(parents=True, exist_ok=True)
    (out / TRUTH_DIR / "surfaces").mkdir(parents=True, exist_ok=True)
    measurements, derived, true_grids = [], {}, {}
    for name in prof_cfg["sections"]:
        if name not in site:
            raise ValueError(f"campaign.profilometer.sections names unknown section {name!r}; known: {sorted(site)}")
        sec = site[name]
        x, y, z, z_true, labels = scan(sec, spec, np.random.default_rng(rng_scan[name]))
        true_grids[name] = (x, y, z_true, labels)
        grid = RoadGrid(z, spec.dx_m, spec.dx_m, x[0], y[0], None, {"section": name})
        write_crg(grid, out / "profilometer" / f"{name}.crg", fill_holes=False, comments=[
            f"roadtex virtual test site, section {name}",
            f"virtual profilometer: step {prof_cfg['dx_mm']} mm, noise {prof_cfg['noise_rms_mm']} mm rms",
        ])
        measurements.append({
            "id": f"profilometer_{name}", "instrument": "profilometer", "section": name,
            "file": f"profilometer/{name}.crg", "format": "opencrg", "units": {"length": "m", "height": "m"},
            "dx_mm": prof_cfg["dx_mm"], "dy_mm": prof_cfg["dx_mm"],
            "metadata": {"noise_rms_mm": prof_cfg["noise_rms_mm"], "model": "roadtex virtual profilometer"},
        })
        derived[name] = {"dropout_fraction": float(np.isnan(z).mean())}
    for name in truth_sections(cfg):
        # A scanned section's true grid came with its scan; evaluate only the others.
        x, y, z_true, labels = true_grids[name] if name in true_grids else site[name].grid(spec.dx_m)
        save_npz(RoadGrid(z_true, spec.dx_m, spec.dx_m, x[0], y[0], None, {"section": name, "truth": True}),
                 out / TRUTH_DIR / "surfaces" / f"{name}.npz")
        np.save(out / TRUTH_DIR / "surfaces" / f"{name}_labels.npy", labels.astype(np.int8))
    st = cfg["stereo_rig"]
    if st["sections"]:
        measurements.append({
            "id": "stereo_calibration", "instrument": "stereo_rig", "role": "calibration",
            "file": f"{stereo.CALIBRATION_DIR}/pairs.csv", "format": "image_pairs_csv", "units": {"length": "m"},
            "metadata": {"pattern": stereo.pattern_metadata(st), "camera": "Point Grey Chameleon CMLN-13S2M (virtual)",
                         "lens_mm": 6.0},
        })
        if st["flatness"]["views"] > 0:
            measurements.append({
                "id": "stereo_flatness", "instrument": "stereo_rig", "role": "flatness",
                "file": f"{stereo.FLATNESS_DIR}/pairs.csv", "format": "image_pairs_csv", "units": {"length": "m"},
                "metadata": stereo.flatness_metadata(st),
            })
    for name in st["sections"]:
        measurements.append({
            "id": f"stereo_{name}", "instrument": "stereo_rig", "role": "road", "section": name,
            "file": f"{stereo.stereo_dir(name)}/pairs.csv", "format": "image_pairs_csv", "units": {"length": "m"},
            "metadata": {"calibration": "stereo_calibration", "mount_height_m": st["mount_height_m"],
                         "odometry": "odometry_m: along-track rig position from the start mark plus the wheel encoder"},
        })
    for brake in trailer_runs.BRAKES:
        for k in trailer_runs.repeats(cfg, brake):
            measurements.append(trailer_runs.manifest_entry(cfg, k, brake))
    measurements += micro_campaign.manifest_entries(cfg, site)
    for name, sec in site.items():
        d = derived.setdefault(name, {})
        paving = getattr(sec, "surface", None)
        if paving is not None:
            paving.layout.table().to_csv(out / TRUTH_DIR / f"setts_{name}.csv", index=False, float_format="%.6g")
            d["n_setts"] = int(paving.layout.n_setts)
        if isinstance(sec, TrailerBlock):
            d["ramp_length_m"] = float(sec.ramp_length_m)
    manifest = {
        "schema_version": 1,
        "campaign": {"name": cfg["name"], "description": "Virtual Belgian paving test site (generated)",
                     "site": "roadtex virtual test site", "generated_by": f"roadtex {roadtex.__version__}, seed {seed}"},
        "sections": {name: sec.describe() for name, sec in site.items()},
        "measurements": measurements,
    }
    write_manifest(manifest, out)
    (out / TRUTH_DIR / "site.json").write_text(json.dumps(
        {"seed": seed, "config": cfg, "labels": {str(k): v for k, v in LABELS.items()}, "derived": derived},
        indent=2, sort_keys=True))
    (out / TRUTH_DIR / EFFECTS_FILE).write_text(yaml.safe_dump(configured_effects(cfg), sort_keys=False))


def configured_effects(cfg: dict) -> dict:
    """The physical effects only the measured world has, as configured (``truth/effects.yaml``).

    The diagnosis tests compare what the pipeline finds with this record; the
    pipeline's own processing never reads it. Each run's truth record adds
    what an effect drew for that run.
    """
    return {"macro": [{"instrument": "wheel_force_transducer", **dict(e)}
                      for e in (cfg.get("wft") or {}).get("effects", [])],
            "micro": [{"instrument": "force_table", **dict(e)}
                      for e in ((cfg.get("micro") or {}).get("effects") or [])]}


def _steps(progress):
    """A vehicle run's ``progress(i, n)`` as messages, at most every tenth of the run."""
    if progress is None:
        return None
    last = [-1]

    def report(i, n):
        decile = int(10 * i / n)
        if decile > last[0]:
            last[0] = decile
            progress(f"step {i} of {n} ({100 * i / n:.0f} %)")
    return report


def _write_part(cfg: dict, out: Path, part: str, progress=None) -> None:
    seed = int(cfg["seed"])
    if part == "core":
        _write_core(cfg, out)
    elif part == "stereo_calibration":
        stereo.write_calibration(cfg["stereo_rig"], seed, out)
        stereo.write_flatness(cfg["stereo_rig"], seed, out)
    elif part.startswith("stereo_") and part.removeprefix("stereo_") in cfg["stereo_rig"]["sections"]:
        name = part.removeprefix("stereo_")
        site = build_site(cfg, seed)
        stereo.write_road_run(cfg["stereo_rig"], seed, site[name], SITE_SECTIONS.index(name), out, progress)
    elif part in parts(cfg) and part.startswith("wft_"):
        brake, k = _wft_part(part)
        trailer_runs.write_run(cfg, k, out, _steps(progress), brake)
    elif part in micro_campaign.parts(cfg):
        micro_campaign.write_part(cfg, part, out, progress)
    else:
        raise ValueError(f"unknown campaign part {part!r}; parts are {parts(cfg)}")


def generate_part(cfg: dict, out_dir: str | Path, part: str, progress=None) -> Path:
    """Write one part of the campaign (see :func:`parts`) into ``out_dir``; ``progress(message)``
    is told of the long parts' steps (pairs rendered, run steps, drag runs written).

    Files are written into a temporary folder and moved into place at the
    end; existing files of the same names are replaced, nothing else in
    ``out_dir`` is touched.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".generating-", dir=out_dir))
    try:
        (tmp / "c").mkdir()
        _write_part(cfg, tmp / "c", part, progress)
        for src in sorted((tmp / "c").rglob("*")):
            if src.is_file():
                dst = out_dir / src.relative_to(tmp / "c")
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out_dir


def generate_campaign(cfg: dict, out_dir: str | Path) -> Path:
    """Write the whole campaign described by the ``campaign`` config block into ``out_dir``."""
    for part in parts(cfg):
        generate_part(cfg, out_dir, part)
    return Path(out_dir)
