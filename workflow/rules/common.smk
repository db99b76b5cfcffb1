# Shared helpers: where the campaign is, which sections and resolutions to process.

import sys
from pathlib import Path

sys.path.insert(0, workflow.basedir)

from roadtex.campaign.manifest import load_campaign
from roadtex.errors import InputError

GENERATED = config["campaign"]["path"] is None
CAMPAIGN_DIR = "results/campaign" if GENERATED else config["campaign"]["path"]
MANIFEST = f"{CAMPAIGN_DIR}/campaign.yaml"


def _fmt_mm(value):
    """Resolution wildcard: millimetres without trailing zeros (1, 5, 0.5)."""
    return f"{float(value):g}"


if GENERATED:
    _ROAD_SECTIONS = list(config["campaign"]["profilometer"]["sections"])
    _NATIVE = {
        s: _fmt_mm(config["campaign"]["profilometer"]["dx_mm"]) for s in _ROAD_SECTIONS
    }
    _ROAD_FILES = {s: f"{CAMPAIGN_DIR}/profilometer/{s}.crg" for s in _ROAD_SECTIONS}
else:
    # A user's campaign exists before the run: validate it now so a bad manifest
    # fails before any job starts, naming the file and the field.
    try:
        _CAMPAIGN = load_campaign(CAMPAIGN_DIR)
    except InputError as exc:
        raise WorkflowError(f"invalid campaign: {exc}")
    _ROAD_SECTIONS = _CAMPAIGN.road_sections()
    _NATIVE, _ROAD_FILES = {}, {}
    for _s in _ROAD_SECTIONS:
        _m = _CAMPAIGN.road_measurement(_s)
        if _m.dx_mm is None:
            raise WorkflowError(
                f"invalid campaign: {MANIFEST}: measurement {_m.id}: dx_mm is required for road measurements"
            )
        _NATIVE[_s] = _fmt_mm(_m.dx_mm)
        _ROAD_FILES[_s] = str(_m.path)

if config["road"]["sections"] is not None:
    _unknown = set(config["road"]["sections"]) - set(_ROAD_SECTIONS)
    if _unknown:
        raise WorkflowError(
            f"config road.sections names {sorted(_unknown)}, which have no road measurement "
            f"in {MANIFEST}; available: {_ROAD_SECTIONS}"
        )
    ROAD_SECTIONS = list(config["road"]["sections"])
else:
    ROAD_SECTIONS = _ROAD_SECTIONS


def native_res(section):
    return _NATIVE[section]


def road_resolutions(section):
    """Native resolution first, then every configured coarser one (duplicates of the native dropped)."""
    coarse = [_fmt_mm(r) for r in config["road"]["resolutions_mm"]]
    return [native_res(section)] + [r for r in coarse if r != native_res(section)]


def subsampled_resolutions():
    return sorted(
        {r for s in ROAD_SECTIONS for r in road_resolutions(s)[1:]}, key=float
    )


def road_file(wildcards):
    return _ROAD_FILES[wildcards.section]


def road_targets():
    out = []
    for s in ROAD_SECTIONS:
        for r in road_resolutions(s):
            out += [
                f"results/road/{s}/road_{r}mm.crg",
                f"results/road/{s}/metrics_{r}mm.json",
                f"results/figures/road_{s}_{r}mm.png",
            ]
    return out


def validation_targets():
    # Only a generated campaign has ground truth; a user's campaign is never validated.
    if not GENERATED:
        return []
    return [f"results/validation/road_{s}.json" for s in ROAD_SECTIONS]


def _regex_alternatives(values):
    return "|".join(v.replace(".", r"\.") for v in sorted(set(values))) or "(?!)"


_NATIVE_SET = {native_res(s) for s in ROAD_SECTIONS}
_COARSE_SET = set(subsampled_resolutions())
if _NATIVE_SET & _COARSE_SET:
    raise WorkflowError(
        f"road resolutions {sorted(_NATIVE_SET & _COARSE_SET)} mm are measured for one section "
        "and subsampled for another; process those sections in separate runs"
    )


def native_grid(wildcards):
    return (
        f"results/road/{wildcards.section}/grid_{native_res(wildcards.section)}mm.npz"
    )


wildcard_constraints:
    section="[A-Za-z][A-Za-z0-9_]*",
