"""The contact share of a tilted tread-block face from its imprints (roadtex/friction/tilted_face.py)."""

import math

import numpy as np
import pandas as pd
import pytest

from roadtex.diagnosis.micro_records import contact_face, pressure_nodes
from roadtex.errors import InputError
from roadtex.friction.tilted_face import TiltedFace

CROWN_M = 0.7e-3
D_M = np.array([1e-3, 2e-3, 3e-3])


def _exponential_face(**kw):
    return TiltedFace(D_M, -np.expm1(-D_M / CROWN_M), **kw)


def test_the_aligned_law_goes_through_the_imprints_and_is_exact_for_a_geometric_law():
    face = _exponential_face()
    np.testing.assert_allclose(face.aligned_fraction(D_M), -np.expm1(-D_M / CROWN_M), rtol=1e-12)
    d = np.array([0.2e-3, 1.5e-3, 4e-3, 6e-3])  # between, before and beyond the imprints
    np.testing.assert_allclose(face.aligned_fraction(d), -np.expm1(-d / CROWN_M), rtol=1e-9)
    assert face.aligned_fraction(0.0) == 0.0
    # The gap of a rank is the inverse.
    rho = np.array([0.1, 0.5, 0.9, 0.999])
    np.testing.assert_allclose(face.aligned_fraction(face.gap_of_rank(rho)), rho, rtol=1e-9)


def test_an_aligned_face_touches_as_its_imprints_say():
    face = _exponential_face()
    for d in D_M:
        assert face.fraction(d, 0.0) == pytest.approx(1.0 - math.exp(-d / CROWN_M), abs=0.02)


def test_a_flat_tilted_face_touches_over_d_over_e_of_its_length():
    # A face in full contact at once (a flat face): tilted by e it touches where e (1 - s) / 2 < d.
    flat = TiltedFace([1e-6], [1.0])
    for d, e in ((1e-3, 2e-3), (1e-3, 4e-3), (3e-3, 5e-3)):
        assert flat.fraction(d, e) == pytest.approx(d / e, abs=0.01)
    assert flat.fraction(2e-3, 1e-3) == pytest.approx(1.0)


def test_a_flat_tilted_face_presses_a_wedge_or_a_trapezoid():
    # Winkler under a flat face: the interference d - e (1 - s) / 2 is a wedge from the leading edge
    # (centroid a third of its length behind the edge) or, in full contact, a trapezoid.
    flat = TiltedFace([1e-6], [1.0])
    for d, e in ((1e-3, 2e-3), (1e-3, 4e-3)):
        assert flat.pressure_centre(d, e) == pytest.approx(1.0 - 2.0 * d / e / 3.0, abs=0.005)
    for d, e in ((2e-3, 1e-3), (3e-3, 0.5e-3)):
        assert flat.pressure_centre(d, e) == pytest.approx(e / (3.0 * (2.0 * d - e)), abs=0.005)


def test_the_pressure_centre_moves_to_the_touching_edge():
    face = _exponential_face()
    assert face.pressure_centre(2e-3, 0.0) == 0.0
    for d in D_M:
        c = [face.pressure_centre(d, e) for e in (0.25e-3, 1e-3, 2e-3, 4e-3, 8e-3)]
        assert np.all(np.diff(c) > 0) and 0 < c[0] and c[-1] < 1
    # a deeper press spreads the load back over the face
    assert face.pressure_centre(1e-3, 2e-3) > face.pressure_centre(2e-3, 2e-3) > face.pressure_centre(3e-3, 2e-3)
    with pytest.raises(ValueError, match="positive displacement"):
        face.pressure_centre(0.0, 1e-3)


def test_tilt_loses_contact_symmetrically_and_most_at_small_displacements():
    face = _exponential_face()
    for d in D_M:
        f = [face.fraction(d, e) for e in (0.0, 0.25e-3, 0.5e-3, 1e-3, 2e-3, 3e-3, 4e-3)]
        assert np.all(np.diff(f) < 0)
        # A small tilt barely changes the area (a paraboloid's contact would only move): r - 1 is of
        # second order in e.
        assert face.pressure_ratio(d, 0.25e-3) - 1.0 < 0.25 * (face.pressure_ratio(d, 0.5e-3) - 1.0) * 1.5
    ratios = [face.pressure_ratio(d, 3e-3) for d in D_M]
    assert ratios[0] > ratios[1] > ratios[2] > 1.0
    assert face.pressure_ratio(2e-3, 0.0) == 1.0


def test_the_contact_law_matches_the_bench_s_tilted_block():
    """The force table's own contact (Winkler columns under a tilted crowned face on the concrete)."""
    import yaml

    from roadtex.site.instruments import force_table as ft
    from roadtex.site.instruments.laser_scanner import ScanTargetsSpec
    from roadtex.site.sections import build_site
    from tests.conftest import REPO

    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    site = build_site(cfg["campaign"], cfg["seed"])
    spec = ft.DragTestSpec(true_step_m=0.1e-3, scan_targets=ScanTargetsSpec(concrete_strip_length_m=0.06))
    line = ft.drag_lines(site, spec)["concrete"]
    surface = ft.DragSurface.prepare(site[line.section], line, spec)
    face = TiltedFace(D_M, -np.expm1(-D_M / spec.face_crown_m))
    for e in (2e-3, -3e-3):
        tilted = ft.DragSurface.prepare(site[line.section], line, ft.DragTestSpec(
            true_step_m=0.1e-3, scan_targets=spec.scan_targets, edge_drop_m=e))
        for d in (1e-3, 2e-3):
            aligned, bench = surface.loaded(d), tilted.loaded(d)
            # Within the concrete's own slope under the block (its 0.2 deg tilt is 0.1 mm over the block).
            assert np.median(bench.contact_fraction) == pytest.approx(face.fraction(d, e), abs=0.035)
            # Less contact and less load; the centre of pressure towards the touching edge.
            assert np.all(bench.fz_N < aligned.fz_N)
            shift = np.median(bench.cp_u_m - aligned.cp_u_m)
            assert shift * np.sign(e) > 1e-3
            # ... by what the face's Winkler pressure centre says (what the table's moments measure)
            assert shift == pytest.approx(face.pressure_centre(d, e) * 0.5 * spec.block_length_m, rel=0.08)
    with pytest.raises(ValueError, match="edge_drop_m"):
        ft.DragTestSpec(edge_drop_m=float("nan"))


@pytest.mark.parametrize("d, f, fragment", [
    ([], [], "at least one"),
    ([1e-3, -1e-3], [0.5, 0.6], "positive"),
    ([1e-3, 2e-3], [0.5, 1.05], r"\(0, 1\]"),
    ([1e-3, 2e-3], [0.6, 0.5], "grow"),
    ([1e-3, 1e-3], [0.5, 0.6], "distinct"),
])
def test_bad_imprint_laws_are_refused(d, f, fragment):
    with pytest.raises(ValueError, match=fragment):
        TiltedFace(d, f)


def test_a_print_of_the_whole_face_ends_the_law():
    # Paint spreading 1 % past the edge is full contact; later prints add nothing.
    face = TiltedFace([1e-3, 2e-3, 3e-3], [0.76, 1.01, 1.0])
    assert face.aligned_fraction(2.5e-3) == pytest.approx(1.0)
    assert face.fraction(1e-3, 0.0) == pytest.approx(0.76, abs=1e-3)


def test_contact_face_from_the_imprint_table_names_the_file():
    areas = pd.DataFrame({"displacement_mm": [1.0, 2.0, 3.0], "contact_area_m2": [4.85e-4, 6.03e-4, 6.29e-4]})
    face = contact_face(areas, 0.032, 0.02)
    assert face.aligned_fraction(2e-3) == pytest.approx(6.03e-4 / 6.4e-4)
    with pytest.raises(InputError, match="contact_area.csv.*contact_area_m2.*grow"):
        contact_face(areas.assign(contact_area_m2=[6e-4, 5e-4, 6.2e-4]), 0.032, 0.02)
    with pytest.raises(InputError, match="displacement_mm"):
        contact_face(areas.drop(columns="displacement_mm"), 0.032, 0.02)


def test_pressure_nodes_start_below_one_and_reach_the_largest_factor():
    nodes = pressure_nodes({"partial_contact": {"max_pressure_factor": 3.0, "pressure_step_decades": 0.1}})
    np.testing.assert_allclose(nodes[:2], [-0.1, 0.0], atol=1e-12)
    assert nodes[-1] >= math.log10(3.0) and nodes[-2] < math.log10(3.0)
    with pytest.raises(ValueError, match="max_pressure_factor"):
        pressure_nodes({"partial_contact": {"max_pressure_factor": 0.5, "pressure_step_decades": 0.1}})
