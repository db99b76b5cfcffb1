"""The artefact schema's checker: each kind of damage a stage could do silently is caught."""

import json
import struct
import zlib

import numpy as np
import pandas as pd
import pytest

from roadtex.artefacts import ArtefactError, _glob_regex, check_file, check_results, load_declaration
from tests.conftest import REPO


def _png(path, w, h):
    raw = b"".join(b"\x00" + b"\x00" * w for _ in range(h))
    chunk = lambda tag, data: struct.pack(">I", len(data)) + tag + data + struct.pack(  # noqa: E731
        ">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


DECL = {
    "ignore": ["results/logs/**"],
    "units": {"suffixes": ["_mm", "_N", "_pct"], "dimensionless": ["n_runs", "/mu_.*/"]},
    "artefacts": [
        {"path": "results/t/*.csv", "kind": "csv", "units": True, "min_rows": 2,
         "columns": {"fz_N": {"finite": True, "min": 0}, "/road_[0-9]+mm_pct/": {"min": 0}, "name": {"type": "text"}}},
        {"path": "results/g/*.npz", "kind": "npz", "arrays": {"z_m": {"ndim": 2, "min_finite_fraction": 0.5}}},
        {"path": "results/j/*.json", "kind": "json", "keys": ["a"], "values": {"b.c": {"min": 0, "max": 1}}},
        {"path": "results/f/*.png", "kind": "png", "min_width": 100, "min_height": 50},
        {"path": "results/o/*.md", "kind": "text", "optional": True, "contains": ["# "]},
    ],
}


def _healthy(root):
    (root / "results" / "t").mkdir(parents=True)
    pd.DataFrame({"name": ["a", "b"], "fz_N": [1.0, 2.0], "road_5mm_pct": [1.0, 3.0], "n_runs": [1, 2],
                  "mu_x": [0.3, 0.4]}).to_csv(root / "results" / "t" / "a.csv", index=False)
    (root / "results" / "g").mkdir()
    np.savez(root / "results" / "g" / "a.npz", z_m=np.zeros((4, 3)))
    (root / "results" / "j").mkdir()
    (root / "results" / "j" / "a.json").write_text(json.dumps({"a": 1, "b": {"c": 0.5}}))
    (root / "results" / "f").mkdir()
    _png(root / "results" / "f" / "a.png", 120, 60)
    (root / "results" / "logs").mkdir()
    (root / "results" / "logs" / "x.log").write_text("anything")


def _problems(root):
    with pytest.raises(ArtefactError) as err:
        check_results(root, DECL)
    return err.value.problems


def test_a_healthy_run_passes_and_counts_its_files(tmp_path):
    _healthy(tmp_path)
    counts = check_results(tmp_path, DECL)
    assert counts["results/t/*.csv"] == 1 and counts["results/o/*.md"] == 0


def test_each_damage_is_named(tmp_path):
    _healthy(tmp_path)
    t = tmp_path / "results" / "t" / "a.csv"
    pd.DataFrame({"name": ["a"], "fz_N": [-1.0], "load": [3.0]}).to_csv(t, index=False)
    np.savez(tmp_path / "results" / "g" / "a.npz", z_m=np.full(5, np.nan))
    (tmp_path / "results" / "j" / "a.json").write_text(json.dumps({"b": {"c": 2}}))
    _png(tmp_path / "results" / "f" / "a.png", 10, 10)
    (tmp_path / "results" / "stray.txt").write_text("?")
    text = "\n".join(_problems(tmp_path))
    for expected in ("a.csv: 1 rows, expected at least 2", "a.csv: column fz_N: minimum -1 < 0",
                     "a.csv: no column matches /road_[0-9]+mm_pct/", "a.csv: column load: a number without a unit",
                     "a.npz: array z_m: 1-D, expected 2-D", "a.npz: array z_m: finite fraction 0 < 0.5",
                     "a.json: key a missing", "a.json: b.c: maximum 2 > 1", "a.png: 10 x 10 px",
                     "results/stray.txt: not declared"):
        assert expected in text, (expected, text)


def test_a_missing_required_file_and_unreadable_files_are_named(tmp_path):
    _healthy(tmp_path)
    (tmp_path / "results" / "f" / "a.png").unlink()
    (tmp_path / "results" / "g" / "a.npz").write_text("not an npz")
    (tmp_path / "results" / "j" / "a.json").write_text("{broken")
    (tmp_path / "results" / "t" / "a.csv").write_text("")
    text = "\n".join(_problems(tmp_path))
    assert "results/f/*.png: no file matches" in text
    assert "a.npz: not a readable NPZ" in text and "a.json: not readable JSON" in text
    assert "a.csv: 0 bytes" in text


def test_nan_where_a_value_must_be(tmp_path):
    _healthy(tmp_path)
    pd.DataFrame({"name": ["a", "b"], "fz_N": [1.0, np.nan], "road_5mm_pct": [1.0, 2.0]}).to_csv(
        tmp_path / "results" / "t" / "a.csv", index=False)
    assert any("column fz_N: 1 of 2 values not finite" in p for p in _problems(tmp_path))


def test_glob_semantics():
    import re

    assert re.fullmatch(_glob_regex("results/*/a.csv"), "results/x/a.csv")
    assert not re.fullmatch(_glob_regex("results/*/a.csv"), "results/x/y/a.csv")
    assert re.fullmatch(_glob_regex("results/**"), "results/x/y/a.csv")
    assert re.fullmatch(_glob_regex("results/table[2-5]_*.csv"), "results/table4_x.csv")
    assert not re.fullmatch(_glob_regex("results/table[2-5]_*.csv"), "results/table7_x.csv")


def test_the_project_declaration_loads_and_refuses_unknown_fields(tmp_path):
    decl = load_declaration(REPO / "workflow" / "schemas" / "artefacts.yaml")
    assert len(decl["artefacts"]) > 40
    (tmp_path / "d.yaml").write_text("artefacts:\n  - {path: a, kind: csv, colums: {}}\n")
    with pytest.raises(ValueError, match="unknown fields"):
        load_declaration(tmp_path / "d.yaml")
    (tmp_path / "e.yaml").write_text("artefacts:\n  - {path: a, kind: xls}\n")
    with pytest.raises(ValueError, match="kind"):
        load_declaration(tmp_path / "e.yaml")
    assert check_file(tmp_path / "e.yaml", {"kind": "text", "contains": ["xls"]}) == []
