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
    speed = [{"window": "whole", "channel": ch, "speed_5kmh_pct": speeds[0], "speed_10kmh_pct": speeds[1],
              "speed_15kmh_pct": speeds[2]} for ch in ("Fx", "Fy", "Fz")]
    t2 = [{"window": "whole", "channel": ch, "tyre_resolution": r, "road_1mm_pct": 1.0, "road_15mm_pct": 2.0}
          for ch in ("Fx", "Fy", "Fz") for r in ("half", "double")]
    return {"table3_quarter_car_road_resolution": pd.DataFrame(rows3), "quarter_car_speed": pd.DataFrame(speed),
            "table2_tyre_resolution": pd.DataFrame(t2)}


def test_claims_that_hold_have_no_reason_and_those_that_do_not_say_why():
    card = scorecard(_vehicle(), None).set_index("claim")
    assert list(card.reset_index().columns) == list(COLUMNS)
    assert card.loc["qc_speed", "agree"] is True and card.loc["qc_speed", "ours"] == "2"
    assert card.loc["tyre_resolution", "agree"] is True
    assert card.loc["fz_growth", "agree"] is True  # Fz grows and is the largest force error at 15 mm
    assert card.loc["qc_10mm", "agree"] is True and card.loc["qc_10mm", "reason"] == ""
    bad = scorecard(_vehicle(fz=(1.0, 0.5, 0.8), fy=(5, 20, 30), speeds=(1, 9, 3)), None).set_index("claim")
    for claim in ("qc_speed", "fz_growth", "qc_10mm"):
        assert bad.loc[claim, "agree"] is False and "docs/" in bad.loc[claim, "reason"]
    assert "does not grow" in bad.loc["fz_growth", "detail"]


def test_a_stage_that_did_not_run_leaves_its_claims_open():
    card = scorecard(_vehicle(), None).set_index("claim")
    for claim in ("trailer_resolution", "trailer_vs_1mm", "friction_displacement", "concrete_sampling"):
        assert card.loc[claim, "agree"] is None and card.loc[claim, "detail"].startswith("not available")
        assert card.loc[claim, "reason"] == "" and card.loc[claim, "thesis_tables"] == ""


def test_a_study_too_small_for_a_claim_leaves_it_open():
    one = {"table6_concrete_displacement": pd.DataFrame({"velocity_m_per_min": [6.0], "disp2_estimation_pct": [9.0]}),
           "table8_paving_displacement": pd.DataFrame({"velocity_m_per_min": [6.0], "disp3_estimation_pct": [9.0]}),
           "table7_concrete_resolution": pd.DataFrame({"velocity_m_per_min": [6.0], "res_0.120mm_pct": [9.0]})}
    card = scorecard(one, None).set_index("claim")
    assert card.loc["friction_displacement", "agree"] is None
    assert "fewer than two displacements" in card.loc["friction_displacement", "detail"]
    assert card.loc["concrete_sampling", "agree"] is None and "0.216 mm" in card.loc["concrete_sampling", "detail"]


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
    assert card.loc["friction_displacement", "agree"] is True
    # ... and where its text states more than its tables hold, the scorecard says so.
    for claim in ("qc_10mm", "trailer_vs_1mm", "concrete_sampling", "paving_sampling"):
        assert card.loc[claim, "agree"] is False
        assert "does not satisfy its statement" in card.loc[claim, "thesis_tables"]
    assert card.loc["qc_speed", "agree"] is None  # the speed study has no table in the thesis


def test_every_claim_names_its_source_and_metric():
    ids = [c.id for c in CLAIMS]
    assert len(ids) == len(set(ids)) >= 10
    for c in CLAIMS:
        assert c.source and c.metric_text and c.thesis_stated and "docs/" in c.reason
