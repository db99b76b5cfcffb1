"""Tying the pairs after a dead-reckoned gap to the layout's known profile (roadtex.stereo.profile_tie)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from roadtex.errors import InputError
from roadtex.stereo.profile_tie import ProfileTie, feature_runs, tie_to_known_profile
from roadtex.stereo.reconstruct import PairCloud
from roadtex.stereo.registration import apply

SEGMENTS = [{"name": "approach", "x_start_m": 0.0, "x_end_m": 0.3, "surface": "floor"},
            {"name": "on_ramp", "x_start_m": 0.3, "x_end_m": 0.6, "surface": "ramp_plate", "rise_m": 0.04},
            {"name": "block", "x_start_m": 0.6, "x_end_m": 1.2, "surface": "paving"},
            {"name": "off_ramp", "x_start_m": 1.2, "x_end_m": 1.5, "surface": "ramp_plate", "rise_m": -0.04},
            {"name": "exit", "x_start_m": 1.5, "x_end_m": 1.8, "surface": "floor"}]
# Pairs 0 floor, 1 on-ramp (no texture), 2-3 block, 4 off-ramp (no texture), 5 exit floor.
METHODS = ["odometry", "odometry", "features", "odometry", "odometry"]
FOOTPRINTS = [(0.0, 0.3), None, (0.6, 0.92), (0.88, 1.2), None, (1.5, 1.8)]


def _rigid(rotvec, t, pivot=(0.0, 0.0, 0.0)):
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    p = np.asarray(pivot, dtype=float)
    out[:3, 3] = p - out[:3, :3] @ p + np.asarray(t, dtype=float)
    return out


def _clouds(rng):
    """Each pair's true road points (the pairs' camera frames are the road frame)."""
    level = {0: 0.0, 2: 0.04, 3: 0.04, 5: 0.0}
    clouds = []
    for k, foot in enumerate(FOOTPRINTS):
        if foot is None:
            clouds.append(PairCloud(f"pair_{k}", np.zeros((0, 3)), np.zeros(0), np.zeros((0, 2)), 0.0))
            continue
        n = 20000
        xy = np.column_stack([rng.uniform(*foot, n), rng.uniform(-0.2, 0.2, n)])
        # Zero-mean relief (setts on the block): the mean plane is the level.
        relief = (0.004 if k in (2, 3) else 0.0003) * rng.standard_normal(n)
        pts = np.column_stack([xy, level[k] + relief])
        if k == 2:
            # The block's chamfered leading edge, 10 mm down over its first 10 mm: inside the margin
            # even where the run's in-plane error moves it 8 mm on.
            edge = np.column_stack([rng.uniform(0.6, 0.61, 4000), rng.uniform(-0.2, 0.2, 4000),
                                    np.full(4000, level[k] - 0.01)])
            pts = np.vstack([pts, edge])
        clouds.append(PairCloud(f"pair_{k}", pts, np.ones(len(pts)), np.zeros((len(pts), 2)), 1.0))
    return clouds


def _dead_reckoned_world():
    """Road-from-camera transforms as a chain with two dead-reckoned gaps leaves them.

    After the on-ramp the block run is heaved, pitched, rolled and also turned
    and shifted in plane; the exit run carries that error and one of its own.
    """
    e1 = _rigid([0.006, -0.004, 0.02], [0.004, -0.003, 0.015], pivot=(0.6, 0.0, 0.04))
    e2 = _rigid([-0.003, 0.008, 0.0], [0.0, 0.0, -0.01], pivot=(1.5, 0.0, 0.0))
    return [np.eye(4), np.eye(4), e1, e1, e2 @ e1, e2 @ e1]


def _mean_plane(points):
    design = np.column_stack([np.ones(points.shape[0]), points[:, 0] - points[:, 0].mean(),
                              points[:, 1] - points[:, 1].mean()])
    return np.linalg.lstsq(design, points[:, 2], rcond=None)[0]


def test_feature_runs_split_at_dead_reckoned_links():
    assert feature_runs(METHODS) == [[0], [1], [2, 3], [4], [5]]
    assert feature_runs([]) == [[0]]


def test_runs_after_gaps_sit_on_the_known_profile_and_keep_their_in_plane_error():
    rng = np.random.default_rng(3)
    clouds, world = _clouds(rng), _dead_reckoned_world()
    tied, report = tie_to_known_profile(world, clouds, METHODS, SEGMENTS, ProfileTie())
    for run, level in (([2, 3], 0.04), ([5], 0.0)):
        pts = np.vstack([apply(tied[i], clouds[i].points) for i in run])
        inner = (pts[:, 0] > pts[:, 0].min() + 0.02) & (pts[:, 0] < pts[:, 0].max() - 0.02)
        a, b, c = _mean_plane(pts[inner])
        assert a == pytest.approx(level, abs=1e-4)  # the relief's sampling error of the mean
        assert abs(b) < 2e-4 and abs(c) < 2e-4
    # Without the margin the chamfer would pull the block's level down.
    no_margin, _ = tie_to_known_profile(world, clouds, METHODS, SEGMENTS, ProfileTie(margin_m=0.0))
    pts = np.vstack([apply(no_margin[i], clouds[i].points) for i in (2, 3)])
    assert _mean_plane(pts[pts[:, 0] > 0.62])[0] - 0.04 > 3e-4
    # Before, the block sat 15 mm high and tilted by several mrad.
    before = _mean_plane(np.vstack([apply(world[i], clouds[i].points) for i in (2, 3)]))
    assert before[0] - 0.04 > 0.01
    applied = [e for e in report if e["applied"]]
    assert [e["pairs"] for e in applied] == [["pair_2", "pair_3"], ["pair_5"]]
    # The block run's error as injected: 15 mm up, pitched 4 and rolled 6 mrad (the turn mixes them a little).
    assert applied[0]["heave_mm"] == pytest.approx(15.0 + 0.3 * 3.94, abs=0.3)  # at its centre, 0.3 m on
    assert applied[0]["pitch_mrad"] == pytest.approx(3.94, abs=0.4)  # 0.13 mrad: the relief's sampling error
    assert applied[0]["roll_mrad"] == pytest.approx(6.04, abs=0.5)  # 0.18 mrad
    assert report[0]["pairs"] == ["pair_0"] and "datum" in report[0]["reason"]
    assert report[0]["level_mm"] == pytest.approx(0.0, abs=0.05)
    # No height says anything of the yaw: the block keeps its turn about the vertical.
    yaw = lambda t: np.arctan2(t[1, 0], t[0, 0])  # noqa: E731
    assert yaw(tied[2]) == pytest.approx(yaw(world[2]), abs=2e-3)
    # The first run defines the frame; a pair is moved with the run it is chained to.
    np.testing.assert_array_equal(tied[0], world[0])
    np.testing.assert_array_equal(tied[1], world[1])
    np.testing.assert_allclose(np.linalg.inv(tied[2]) @ tied[3], np.linalg.inv(world[2]) @ world[3], atol=1e-12)
    np.testing.assert_allclose(np.linalg.inv(tied[3]) @ tied[4], np.linalg.inv(world[3]) @ world[4], atol=1e-12)
    assert [e.get("reason") for e in report[1:] if not e["applied"]] == ["no correlated points"] * 2
    # The input is left alone.
    np.testing.assert_array_equal(world[2], _dead_reckoned_world()[2])


def test_the_run_the_frame_is_levelled_on_stays_and_is_the_datum():
    """A section whose first pairs see nothing: the frame is levelled on the block, 40 mm up.

    The road frame then puts the block at z = 0; the exit floor, chained after a
    dead-reckoned off-ramp and tilted, must come to the block's level less the
    rise, and the block must not be moved to the layout's 40 mm.
    """
    rng = np.random.default_rng(9)
    clouds = _clouds(rng)
    clouds[0] = PairCloud("pair_0", np.zeros((0, 3)), np.zeros(0), np.zeros((0, 2)), 0.0)
    frame_shift = _rigid([0.0, 0.0, 0.0], [0.0, 0.0, -0.04])
    err = _rigid([0.004, 0.006, 0.0], [0.0, 0.0, 0.012], pivot=(1.5, 0.0, 0.0))
    world = [frame_shift] * 4 + [err @ frame_shift] * 2
    tied, report = tie_to_known_profile(world, clouds, METHODS, SEGMENTS, ProfileTie(), frame_pair=2)
    np.testing.assert_array_equal(tied[2], world[2])
    np.testing.assert_array_equal(tied[3], world[3])
    assert report[0]["pairs"] == ["pair_2", "pair_3"] and report[0]["level_mm"] == pytest.approx(-40.0, abs=0.1)
    a, b, c = _mean_plane(apply(tied[5], clouds[5].points))
    assert a == pytest.approx(-0.04, abs=1e-4) and abs(b) < 2e-4 and abs(c) < 2e-4
    assert report[-1]["applied"] and report[-1]["heave_mm"] == pytest.approx(12.0 - 0.15 * 6, abs=0.3)  # its pitch about 1.5 m, 0.15 m back


def test_tie_off_sparse_runs_and_implausible_corrections():
    rng = np.random.default_rng(5)
    clouds, world = _clouds(rng), _dead_reckoned_world()
    off, report = tie_to_known_profile(world, clouds, METHODS, SEGMENTS, ProfileTie(enabled=False))
    assert report == [] and all(np.array_equal(a, b) for a, b in zip(off, world))
    few, report = tie_to_known_profile(world, clouds, METHODS, SEGMENTS, ProfileTie(min_points=10 ** 6))
    assert not any(e["applied"] for e in report) and "fewer than" in report[2]["reason"]
    # Points spanning less than min_extent: the level is tied, the tilt left as chained.
    narrow, report = tie_to_known_profile(world, clouds, METHODS, SEGMENTS, ProfileTie(min_extent_m=0.5))
    assert report[2]["applied"] and "span" in report[2]["tilt"] and report[2]["pitch_mrad"] == 0.0
    pts = np.vstack([apply(narrow[i], clouds[i].points) for i in (2, 3)])
    level = pts[(pts[:, 0] > 0.62) & (pts[:, 0] < 1.18), 2].mean()
    assert level == pytest.approx(0.04, abs=1e-4)
    np.testing.assert_allclose(narrow[2][:3, :3], world[2][:3, :3], atol=1e-15)
    # A layout that says the block is 100 mm lower than measured: the rule must fail, naming it.
    wrong = [dict(s, rise_m=s["rise_m"] - 0.1 if s["rise_m"] > 0 else s["rise_m"] + 0.1) if "rise_m" in s else s
             for s in SEGMENTS]
    with pytest.raises(InputError, match=r"pair_2\.\.pair_3.*rise_m"):
        tie_to_known_profile(world, clouds, METHODS, wrong, ProfileTie(), source="trailer_block")
    with pytest.raises(ValueError, match="4 link methods for 6 pairs; expected 5"):
        tie_to_known_profile(world, clouds, METHODS[:-1], SEGMENTS)
    with pytest.raises(ValueError, match="expected one of"):
        feature_runs(["features", "guessed"])
    # NaN points (a failed triangulation) are left out, not spread into the correction.
    clouds[3].points[:50] = np.nan
    tied, report = tie_to_known_profile(world, clouds, METHODS, SEGMENTS, ProfileTie())
    assert all(np.isfinite(t).all() for t in tied) and report[2]["applied"]


def test_profile_tie_reads_its_config():
    tie = ProfileTie.from_config({"enabled": True, "margin_mm": 10, "min_points": 50, "min_extent_mm": 80,
                                  "max_heave_mm": 20, "max_tilt_deg": 1})
    assert tie.min_extent_m == pytest.approx(0.08)
    assert tie.margin_m == pytest.approx(0.01) and tie.max_heave_m == pytest.approx(0.02)
    assert tie.max_tilt_rad == pytest.approx(np.deg2rad(1))
