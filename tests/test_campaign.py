"""Campaign manifest validation: every malformed manifest names the file and the field."""

import copy

import numpy as np
import pytest
import yaml

from roadtex.campaign.manifest import load_campaign
from roadtex.errors import InputError
from roadtex.surface.crg import write_crg
from roadtex.surface.grid import RoadGrid, save_npz
from roadtex.surface.road_import import import_road

VALID = {
    "schema_version": 1,
    "campaign": {"name": "test"},
    "sections": {"track": {"kind": "paving", "length_m": 0.2, "width_m": 0.05,
                           "segments": [{"name": "all", "x_start_m": 0.0, "x_end_m": 0.2, "surface": "granite"}]}},
    "measurements": [{"id": "scan", "instrument": "profilometer", "section": "track", "file": "scan.crg",
                      "format": "opencrg", "units": {"length": "m", "height": "m"}, "dx_mm": 1, "dy_mm": 1}],
}


def make_campaign(root, manifest=None, dx=0.001):
    root.mkdir(parents=True, exist_ok=True)
    z = np.random.default_rng(0).normal(size=(201, 51)) * 1e-3
    write_crg(RoadGrid(z, dx, dx, 0.0, -0.025), root / "scan.crg")
    (root / "campaign.yaml").write_text(yaml.safe_dump(manifest or VALID))
    return root


def test_valid_campaign_loads_and_imports(tmp_path):
    c = load_campaign(make_campaign(tmp_path / "c"))
    assert c.road_sections() == ["track"]
    g = import_road(c, "track")
    assert g.shape == (201, 51)
    assert g.meta["measurement_id"] == "scan"


def test_npz_road_is_accepted(tmp_path):
    root = make_campaign(tmp_path / "c")
    save_npz(RoadGrid(np.zeros((10, 5)), 0.001, 0.001), root / "grid.npz")
    m = copy.deepcopy(VALID)
    m["measurements"][0].update(file="grid.npz", format="roadtex_npz")
    (root / "campaign.yaml").write_text(yaml.safe_dump(m))
    assert import_road(load_campaign(root), "track").shape == (10, 5)


def _mutate(path, value):
    m = copy.deepcopy(VALID)
    node = m
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return m


@pytest.mark.parametrize("path, value, field", [
    (("schema_version",), 2, "schema_version"),
    (("campaign",), KeyError, "(top level)"),
    (("sections", "track", "length_m"), -1.0, "sections.track.length_m"),
    (("sections", "track", "kind"), "motorway", "sections.track.kind"),
    (("measurements", 0, "units", "height"), "mm", "measurements[0].units.height"),
    (("measurements", 0, "dx_mm"), 0, "measurements[0].dx_mm"),
    (("measurements", 0, "format"), "csv", "measurements[0].format"),
    (("measurements", 0, "instrument"), "tape_measure", "measurements[0].instrument"),
    (("measurements", 0, "section"), "elsewhere", "measurements[0].section"),
    (("measurements", 0, "file"), "missing.crg", "measurements[0].file"),
    (("measurements", 0, "file"), "truth/scan.crg", "measurements[0].file"),
    (("sections", "track", "segments", 0, "x_end_m"), -1.0, "sections.track.segments[0]"),
    # a lean written in mm/m where m/m is asked for
    (("sections", "track", "segments", 0, "cross_slope_m_per_m"), 20.0,
     "sections.track.segments[0].cross_slope_m_per_m"),
    (("sections", "track", "segments", 0, "rise_m"), "60 mm", "sections.track.segments[0].rise_m"),
])
def test_bad_manifest_names_file_and_field(tmp_path, path, value, field):
    root = make_campaign(tmp_path / "c", _mutate(path, value))
    with pytest.raises(InputError) as err:
        load_campaign(root)
    assert err.value.field == field, str(err.value)
    assert str(root / "campaign.yaml") in str(err.value)


def test_duplicate_ids(tmp_path):
    m = copy.deepcopy(VALID)
    m["measurements"].append(copy.deepcopy(m["measurements"][0]))
    with pytest.raises(InputError, match="duplicate measurement id"):
        load_campaign(make_campaign(tmp_path / "c", m))


def test_missing_and_unparsable_manifest(tmp_path):
    with pytest.raises(InputError, match="campaign manifest not found"):
        load_campaign(tmp_path)
    (tmp_path / "campaign.yaml").write_text("sections: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_campaign(tmp_path)


def test_step_mismatch_between_manifest_and_file(tmp_path):
    root = make_campaign(tmp_path / "c", _mutate(("measurements", 0, "dx_mm"), 2), dx=0.001)
    with pytest.raises(InputError, match="manifest") as err:
        import_road(load_campaign(root), "track")
    assert err.value.field == "dx_mm"


def test_shipped_real_campaign_manifest_is_valid():
    from tests.conftest import REAL_CRG, REPO

    c = load_campaign(REPO / "config" / "campaigns" / "real_belgian_block", check_files=REAL_CRG.is_file())
    assert c.road_sections() == ["belgian_block"]


def _with_flatness(root, metadata):
    m = copy.deepcopy(VALID)
    (root / "flat").mkdir(parents=True, exist_ok=True)
    (root / "flat" / "pairs.csv").write_text("pair_id,left,right\n")
    (root / "cal.csv").write_text("pair_id,left,right\n")
    m["measurements"] += [
        {"id": "cal", "instrument": "stereo_rig", "role": "calibration", "file": "cal.csv", "format": "image_pairs_csv",
         "units": {"length": "m"}, "metadata": {"pattern": {"type": "chessboard", "rows": 6, "cols": 9, "square_mm": 25}}},
        {"id": "flat", "instrument": "stereo_rig", "role": "flatness", "file": "flat/pairs.csv",
         "format": "image_pairs_csv", "units": {"length": "m"}, "metadata": metadata},
    ]
    return make_campaign(root, m)


def test_flatness_measurement_is_found_and_checked(tmp_path):
    c = load_campaign(_with_flatness(tmp_path / "ok", {"calibration": "cal", "flatness_um": 3.0}))
    assert c.stereo_flatness().id == "flat"
    assert load_campaign(make_campaign(tmp_path / "none")).stereo_flatness() is None
    with pytest.raises(InputError) as err:
        load_campaign(_with_flatness(tmp_path / "neg", {"flatness_um": -1}))
    assert err.value.field == "measurements[2].metadata.flatness_um"
    with pytest.raises(InputError) as err:
        load_campaign(_with_flatness(tmp_path / "badcal", {"calibration": "scan", "flatness_um": 3}))
    assert err.value.field == "measurements[2].metadata.calibration"


def test_flatness_fit_needs_the_certified_flatness(tmp_path):
    from roadtex.stereo.flatness import campaign_bias

    c = load_campaign(_with_flatness(tmp_path / "c", {"calibration": "cal"}))
    with pytest.raises(InputError) as err:
        campaign_bias(c, tmp_path / "calibration.json", {})
    assert err.value.field == "measurements[flat].metadata.flatness_um"
