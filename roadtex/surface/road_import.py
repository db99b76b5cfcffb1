"""Importing a section's road height measurement from a campaign into a RoadGrid."""

from __future__ import annotations

from roadtex.campaign.manifest import Campaign
from roadtex.errors import InputError
from roadtex.surface.crg import read_crg
from roadtex.surface.grid import RoadGrid, load_npz

# Relative tolerance between the manifest's stated step and the file's own step.
_STEP_RTOL = 1e-3


def import_stereo_road(campaign: Campaign, section: str, grid_path) -> RoadGrid:
    """The road grid the stereo stage reconstructed for ``section``."""
    m = campaign.stereo_road(section)
    if m is None:
        raise InputError(campaign.manifest_path, "measurements", f"section {section!r} has no stereo images")
    grid = load_npz(grid_path)
    grid.meta.update({"section": section, "measurement_id": m.id, "instrument": m.instrument,
                      "source": str(m.path), "source_format": "stereo"})
    return grid


def import_road(campaign: Campaign, section: str) -> RoadGrid:
    """Read the profilometer measurement of ``section`` and check it against the manifest.

    Raises
    ------
    InputError
        If the file is damaged, or its sampling steps differ from the
        manifest's ``dx_mm``/``dy_mm``.
    """
    m = campaign.road_measurement(section)
    if m.format == "opencrg":
        grid = read_crg(m.path, section=section)
    elif m.format == "roadtex_npz":
        grid = load_npz(m.path)
    else:  # the schema admits only the formats above
        raise InputError(campaign.manifest_path, f"measurements[{m.id}].format", f"unsupported format {m.format!r}")
    for key, step in (("dx_mm", grid.dx), ("dy_mm", grid.dy)):
        stated = getattr(m, key)
        if stated is not None and abs(step * 1e3 - stated) > _STEP_RTOL * stated:
            raise InputError(m.path, key, f"file has a step of {step * 1e3:g} mm but the manifest "
                             f"({campaign.manifest_path}) states {stated:g} mm")
    grid.meta.update({"section": section, "measurement_id": m.id, "instrument": m.instrument,
                      "source": str(m.path), "source_format": m.format})
    return grid
