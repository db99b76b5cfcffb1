"""Generate a campaign from the virtual test site.

Layout written (see docs/campaign.md)::

    campaign.yaml                       manifest: files, instruments, units, sections
    profilometer/<section>.crg          road scans (OpenCRG KRBI, metres)
    truth/site.json                     the generating config, seed and derived facts
    truth/surfaces/<section>.npz        noise-free heights at the scan step (roadtex NPZ)
    truth/surfaces/<section>_labels.npy surface labels (see roadtex.site.sections.LABELS)
    truth/setts_<section>.csv           the sett layout of paving sections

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

import roadtex
from roadtex.campaign.manifest import MANIFEST, TRUTH_DIR, write_manifest
from roadtex.site.instruments.profilometer import ProfilometerSpec, scan
from roadtex.site.sections import LABELS, TrailerBlock, build_site
from roadtex.surface.crg import write_crg
from roadtex.surface.grid import RoadGrid, save_npz


def campaign_files(cfg: dict) -> list[str]:
    """Relative paths of the files :func:`generate_campaign` writes (for workflow outputs)."""
    files = [MANIFEST, f"{TRUTH_DIR}/site.json"]
    for s in cfg["profilometer"]["sections"]:
        files += [f"profilometer/{s}.crg", f"{TRUTH_DIR}/surfaces/{s}.npz", f"{TRUTH_DIR}/surfaces/{s}_labels.npy"]
    return files


def _write(cfg: dict, out: Path) -> None:
    seed = int(cfg["seed"])
    site = build_site(cfg, seed)
    prof_cfg = cfg["profilometer"]
    spec = ProfilometerSpec(prof_cfg["dx_mm"] * 1e-3, prof_cfg["noise_rms_mm"] * 1e-3,
                            prof_cfg["dropout_slope_deg"], prof_cfg["dropout_probability"])
    rng_scan = dict(zip(prof_cfg["sections"], np.random.SeedSequence([seed, 1]).spawn(len(prof_cfg["sections"]))))
    (out / "profilometer").mkdir(parents=True)
    (out / TRUTH_DIR / "surfaces").mkdir(parents=True)
    measurements, derived = [], {}
    for name in prof_cfg["sections"]:
        if name not in site:
            raise ValueError(f"campaign.profilometer.sections names unknown section {name!r}; known: {sorted(site)}")
        sec = site[name]
        x, y, z, z_true, labels = scan(sec, spec, np.random.default_rng(rng_scan[name]))
        grid = RoadGrid(z, spec.dx_m, spec.dx_m, x[0], y[0], None, {"section": name})
        write_crg(grid, out / "profilometer" / f"{name}.crg", fill_holes=False, comments=[
            f"roadtex virtual test site, section {name}",
            f"virtual profilometer: step {prof_cfg['dx_mm']} mm, noise {prof_cfg['noise_rms_mm']} mm rms",
        ])
        save_npz(RoadGrid(z_true, spec.dx_m, spec.dx_m, x[0], y[0], None, {"section": name, "truth": True}),
                 out / TRUTH_DIR / "surfaces" / f"{name}.npz")
        np.save(out / TRUTH_DIR / "surfaces" / f"{name}_labels.npy", labels.astype(np.int8))
        measurements.append({
            "id": f"profilometer_{name}", "instrument": "profilometer", "section": name,
            "file": f"profilometer/{name}.crg", "format": "opencrg", "units": {"length": "m", "height": "m"},
            "dx_mm": prof_cfg["dx_mm"], "dy_mm": prof_cfg["dx_mm"],
            "metadata": {"noise_rms_mm": prof_cfg["noise_rms_mm"], "model": "roadtex virtual profilometer"},
        })
        derived[name] = {"dropout_fraction": float(np.isnan(z).mean())}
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


def generate_campaign(cfg: dict, out_dir: str | Path) -> Path:
    """Write the campaign described by the ``campaign`` config block into ``out_dir``.

    Existing files of the same names are replaced; nothing else in ``out_dir``
    is touched.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".generating-", dir=out_dir))
    try:
        _write(cfg, tmp / "c")
        for src in sorted((tmp / "c").rglob("*")):
            if src.is_file():
                dst = out_dir / src.relative_to(tmp / "c")
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out_dir
