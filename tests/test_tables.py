import json

import pandas as pd
import pytest

from roadtex.errors import InputError
from roadtex.tables.markdown import to_markdown
from roadtex.tables.records import read_json_records
from roadtex.tables.road_summary import COLUMNS, read_metrics, road_summary


def test_records_name_file_and_missing_key(tmp_path):
    (tmp_path / "a.json").write_text(json.dumps({"x": 1}))
    (tmp_path / "b.json").write_text("{broken")
    assert read_json_records([tmp_path / "a.json"], ["x"], "thing") == [{"x": 1}]
    with pytest.raises(InputError, match="a.json") as err:
        read_json_records([tmp_path / "a.json"], ["x", "y"], "thing")
    assert err.value.field == "y"
    with pytest.raises(InputError, match="b.json"):
        read_json_records([tmp_path / "b.json"], ["x"], "thing")
    (tmp_path / "c.json").write_text("[1, 2]")
    with pytest.raises(InputError, match="c.json: file: a thing must be a JSON object, got list"):
        read_json_records([tmp_path / "c.json"], ["x"], "thing")


def test_road_summary_sorted_with_units(tmp_path):
    recs = []
    for s, dx in [("b", 10.0), ("a", 5.0), ("a", 1.0)]:
        rec = {k: 0.0 for k in COLUMNS}
        rec.update(section=s, dx_mm=dx, subsample_method="none", iso_class="D")
        p = tmp_path / f"{s}{dx}.json"
        p.write_text(json.dumps(rec))
        recs.append(p)
    df = road_summary(read_metrics(recs))
    assert list(zip(df["section"], df["dx_mm"])) == [("a", 1.0), ("a", 5.0), ("b", 10.0)]
    assert "iri_m_per_km" in df.columns and "rms_height_mm" in df.columns


def test_markdown():
    md = to_markdown(pd.DataFrame({"a_mm": [1.23456, float("nan")], "b": ["x", None]}))
    assert md.splitlines()[0] == "| a_mm | b |"
    assert "| 1.235 | x |" in md and "|  |  |" in md
