"""The claims scorecard (roadtex/tables/claims.py): the thesis's conclusions read as metrics on the tables."""

import pandas as pd
import pytest

from roadtex.tables.claims import CLAIMS, COLUMNS, read_thesis_tables, scorecard
from tests.conftest import REPO

THESIS = REPO.parent / "shared" / "thesis" / "tables"


def _vehicle(fz=(2.0, 3.0, 4.0), fy=(1.0, 1.5, 2.0), speeds=(1.0, 2.0, 3.0)):
    rows3 = [{"window": "whole", "channel": ch, "road_5mm_pct": v[0], "road_10mm_pct": v[1], "road_15mm_pct": v[2]}
             for ch, v in (("Fx", (1.0, 1.2, 1.4)), ("Fy", fy), ("Fz", fz), ("Mx", (1, 1, 1)), ("My", (1, 1, 1)),
                           ("Mz", (1, 1, 1)))]
    # 60 km/h lies beyond the thesis's stability limit: the speed claim leaves it out.
    speed = [{"window": "whole", "channel": ch, "speed_5kmh_pct": speeds[0], "speed_10kmh_pct": speeds[1],
              "speed_15kmh_pct": speeds[2], "speed_60kmh_pct": 90.0} for ch in ("Fx", "Fy", "Fz")]
    t2 = [{"window": "whole", "channel": ch, "tyre_resolution": r, "road_1mm_pct": 1.0, "road_15mm_pct": 2.0}
          for ch in ("Fx", "Fy", "Fz") for r in ("half", "double")]
    return {"table3_quarter_car_road_resolution": pd.DataFrame(rows3), "quarter_car_speed": pd.DataFrame(speed),
            "table2_tyre_resolution": pd.DataFrame(t2)}


def test_claims_that_hold_have_no_reason_and_those_that_do_not_say_why():
    card = scorecard(_vehicle(), None).set_index("claim")
    assert list(card.reset_index().columns) == list(COLUMNS)
    assert card.loc["qc_speed", "agree"] is True and card.loc["qc_speed", "ours"] == "2"
    assert card.loc["tyre_resolution", "agree"] is True
    assert card.loc["qc_10mm", "agree"] is True and card.loc["qc_10mm", "reason"] == ""
    # Fz grows by the most but stays small: the thesis calls its 22 % significant.
    assert card.loc["fz_growth", "agree"] is False and "Fz +2" in card.loc["fz_growth", "detail"]
    assert scorecard(_vehicle(fz=(5.0, 15.0, 22.0)), None).set_index("claim").loc["fz_growth", "agree"] is True
    bad = scorecard(_vehicle(fz=(1.0, 0.5, 0.8), fy=(5, 20, 30), speeds=(1, 9, 3)), None).set_index("claim")
    for claim in ("qc_speed", "fz_growth", "qc_10mm"):
        assert bad.loc[claim, "agree"] is False and "docs/" in bad.loc[claim, "reason"]
    assert "does not grow" in bad.loc["fz_growth", "detail"]
    assert "Fy 20" in bad.loc["qc_10mm", "detail"]  # the failing channels, from the table


def test_a_stage_that_did_not_run_leaves_its_claims_open():
    card = scorecard(_vehicle(), None).set_index("claim")
    for claim in ("trailer_resolution", "trailer_vs_1mm", "concrete_displacement", "concrete_sampling"):
        assert card.loc[claim, "agree"] is None and card.loc[claim, "detail"].startswith("not available")
        assert card.loc[claim, "reason"] == "" and card.loc[claim, "thesis_tables"] == ""


def test_a_study_too_small_for_a_claim_leaves_it_open():
    one = {"table6_concrete_displacement": pd.DataFrame({"velocity_m_per_min": [6.0], "disp2_estimation_pct": [9.0],
                                                          "disp2_experimental_pct": [8.0]}),
           "table8_paving_displacement": pd.DataFrame({"velocity_m_per_min": [6.0], "disp3_estimation_pct": [9.0]}),
           "table7_concrete_resolution": pd.DataFrame({"velocity_m_per_min": [6.0], "res_0.120mm_pct": [9.0]})}
    card = scorecard(one, None).set_index("claim")
    assert card.loc["concrete_displacement", "agree"] is None
    assert "fewer than 2 levels" in card.loc["concrete_displacement", "detail"]
    assert card.loc["concrete_sampling", "agree"] is None


def test_a_table_without_the_columns_a_claim_reads_names_itself():
    broken = {"table3_quarter_car_road_resolution": pd.DataFrame({"channel": ["Fz"], "road_5mm": [1.0]})}
    with pytest.raises(ValueError, match="table3_quarter_car_road_resolution: no road_<level> columns"):
        scorecard(broken, None)
    with pytest.raises(ValueError, match="no column 'channel'"):
        scorecard({"table2_tyre_resolution": pd.DataFrame({"x": [1]})}, None)


def test_our_table4_layout_reads_the_resolution_columns_only():
    # Our Table 4 has spread, offset, held-out and extended columns beside the resolutions, and a paving window.
    rows = []
    for window, shift in (("whole", 0.0), ("paving", 50.0)):
        for ch in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"):
            rows.append({"window": window, "channel": ch, "road_1mm_pct": 10 + shift, "road_1mm_spread_pct": 99.0,
                         "road_1mm_max_abs_offset_mm": 80.0, "road_5mm_pct": 10.5 + shift, "road_15mm_pct": 12 + shift,
                         "road_1mm_heldout_pct": 70.0, "extended_1mm_heldout_pct": 1.0, "n_repeats": 4,
                         "unstable_runs": None})
    card = scorecard({"table4_trailer_sim_vs_experiment": pd.DataFrame(rows)}, None).set_index("claim")
    assert card.loc["trailer_resolution", "ours"] == "2" and card.loc["trailer_resolution", "agree"] is True
    assert card.loc["trailer_1mm_5mm", "agree"] is True


def test_missing_thesis_tables_are_said_not_invented(tmp_path):
    tables, message = read_thesis_tables(tmp_path / "nowhere")
    assert tables is None and "not found" in message


@pytest.mark.skipif(not THESIS.is_dir(), reason=f"the thesis's tables are not at {THESIS} (../shared beside the clone)")
def test_the_thesis_s_own_tables_read_by_the_same_metrics():
    thesis, _ = read_thesis_tables(THESIS)
    assert len(thesis) == 8
    card = scorecard(thesis, thesis).set_index("claim")
    # Read on its own tables, the metric gives what the thesis printed ...
    assert card.loc["tyre_resolution", "ours"] == "4"
    assert card.loc["fz_growth", "ours"] == "5 -> 22" and card.loc["fz_growth", "agree"] is True
    assert card.loc["concrete_displacement", "agree"] is True and card.loc["paving_displacement", "agree"] is True
    # Its sampling limits are where its tables' error rises most.
    assert card.loc["concrete_sampling", "ours"] == "0.216 mm" and card.loc["concrete_sampling", "agree"] is True
    assert card.loc["paving_sampling", "ours"] == "0.144 mm" and card.loc["paving_sampling", "agree"] is True
    # ... and where its text states more than its tables hold, the scorecard says so.
    for claim in ("qc_10mm", "trailer_vs_1mm"):
        assert card.loc[claim, "agree"] is False
        assert "does not satisfy its statement" in card.loc[claim, "thesis_tables"]
    assert card.loc["qc_speed", "agree"] is None  # the speed study has no table in the thesis


def test_every_claim_names_its_source_and_metric():
    ids = [c.id for c in CLAIMS]
    assert len(ids) == len(set(ids)) >= 17
    for c in CLAIMS:
        assert c.source and c.metric_text and c.thesis_stated and "docs/" in c.reason


def test_the_claims_on_runs_temperatures_and_conditions():
    runs = pd.DataFrame({"vehicle": ["quarter_car"] * 3 + ["trailer"], "speed_kmh": [5, 15, 60, 5],
                         "stable": [True, True, True, True], "no_contact_fraction": [0.0, 0.0, 0.015, 0.2]})
    temps = pd.DataFrame({"surface": ["concrete", "concrete", "paving"], "rise_K": [18.0, 22.0, 5.0]})
    cond = pd.DataFrame({"surface": ["concrete"] * 4, "displacement_mm": [1, 2, 1, 2], "resolution_mm": [0.12] * 2 + [0.24] * 2,
                         "mu_klueppel_zener_mean": [0.5, 0.4, 9.0, 9.5]})
    card = scorecard({"vehicle_runs": runs, "temperatures": temps, "friction_conditions": cond}, None).set_index("claim")
    assert card.loc["qc_unstable", "agree"] is True  # contact lost at 60 km/h only (the trailer does not count)
    assert card.loc["flash_rise", "agree"] is True and card.loc["flash_rise", "ours"] == "20 vs 5 K"
    # At the finest scan the estimate falls with the displacement (the coarse scan's rise does not count).
    assert card.loc["estimate_displacement", "agree"] is False and "0.5 / 0.4" in card.loc["estimate_displacement", "detail"]
    runs.loc[0, "no_contact_fraction"] = 0.01
    assert scorecard({"vehicle_runs": runs}, None).set_index("claim").loc["qc_unstable", "agree"] is False
