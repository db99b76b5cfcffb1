"""The report's table pages: title, values, notes and provenance from the table's own files."""

import html
import json

import pandas as pd
import pytest

from roadtex.errors import InputError
from roadtex.provenance import provenance, write_sidecar
from roadtex.report.table_pages import parse_markdown_page, table_page
from roadtex.tables.markdown import write_table
from tests.conftest import REPO


def _table(tmp_path, notes="First note\nwrapped.\n\nSecond note."):
    df = pd.DataFrame({"channel": ["Fx", "Fz"], "road_5mm_pct": [1.234567, float("nan")], "n_repeats": [2, 2]})
    write_table(df, tmp_path / "t.csv", tmp_path / "t.md", "Table 9: a test", notes)
    return df


def test_page_has_title_values_and_notes(tmp_path):
    _table(tmp_path)
    page = table_page(tmp_path / "t.csv", tmp_path / "t.md")
    assert "<h1>Table 9: a test</h1>" in page
    assert "<th>road_5mm_pct</th>" in page and "<td>1.235</td>" in page
    # a missing value is an empty cell, not 'nan'
    rows = page.split("<tbody>")[1].split("</tbody>")[0]
    assert "<td class=\"text\">Fz</td><td></td><td>2</td>" in rows and "nan" not in rows.lower()
    assert '<p class="note">First note wrapped.</p>' in page and '<p class="note">Second note.</p>' in page
    assert "Source: t.csv (2 rows)" in page


def test_text_is_escaped(tmp_path):
    df = pd.DataFrame({"claim": ["a <b> & c"], "x": [1.0]})
    write_table(df, tmp_path / "t.csv", tmp_path / "t.md", "T <1>")
    page = table_page(tmp_path / "t.csv", tmp_path / "t.md")
    assert html.escape("a <b> & c") in page and "<b>" not in page and "T &lt;1&gt;" in page


def test_the_sidecar_names_config_seed_and_commit(tmp_path):
    _table(tmp_path)
    cfg = {"seed": 7, "x_mm": 1.0}
    write_sidecar(provenance(cfg, REPO), tmp_path / "t.json", table="t")
    record = json.loads((tmp_path / "t.json").read_text())
    page = table_page(tmp_path / "t.csv", tmp_path / "t.md", tmp_path / "t.json")
    assert f"config {record['config_sha256'][:12]}" in page and "seed 7" in page
    if record["git"] and record["git"].get("commit"):
        assert record["git"]["commit"][:12] in page


def test_bad_files_are_named(tmp_path):
    _table(tmp_path)
    with pytest.raises(InputError, match="missing.csv: file: missing"):
        table_page(tmp_path / "missing.csv", tmp_path / "t.md")
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(InputError, match="empty.csv: file: not a readable CSV"):
        table_page(tmp_path / "empty.csv", tmp_path / "t.md")
    (tmp_path / "plain.md").write_text("no title here\n| a |\n")
    with pytest.raises(InputError, match="plain.md: title"):
        table_page(tmp_path / "t.csv", tmp_path / "plain.md")
    with pytest.raises(InputError, match="x.md: table"):
        parse_markdown_page("# A title\n\nno table\n", "x.md")
    (tmp_path / "side.json").write_text("{not json")
    with pytest.raises(InputError, match="side.json: file: not JSON"):
        table_page(tmp_path / "t.csv", tmp_path / "t.md", tmp_path / "side.json")
    (tmp_path / "side2.json").write_text(json.dumps({"seed": 1}))
    with pytest.raises(InputError, match="side2.json: config_sha256"):
        table_page(tmp_path / "t.csv", tmp_path / "t.md", tmp_path / "side2.json")
