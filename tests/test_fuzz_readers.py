"""Property-based fuzzing of the readers a user's files meet first: the campaign manifest, the
wheel-force CSV and the road grids. Whatever the bytes, a reader either returns what it
promises or raises InputError naming the file; never a KeyError, a TypeError or an index
error from deep inside, and never a silently wrong object."""

from __future__ import annotations

import copy
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadtex.campaign.manifest import load_campaign
from roadtex.campaign.wft import read_wft_csv, wft_columns
from roadtex.errors import InputError
from roadtex.surface.crg import read_crg
from roadtex.surface.grid import RoadGrid, load_npz, save_npz
from tests.test_campaign import VALID, make_campaign

# Bounded: the fuzzing must fit the suite's time (a few seconds per reader), deterministic per run.
FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

_SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True),
                     st.text(max_size=8), st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=3),
                                                                                               st.integers(), max_size=2))


def _paths(d, prefix=()):
    """Every (path, value) of a nested manifest, lists indexed."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield prefix + (k,), v
            yield from _paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield prefix + (i,), v
            yield from _paths(v, prefix + (i,))


_MANIFEST_PATHS = [p for p, _ in _paths(VALID)]


def _set(d, path, value):
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = value


def _drop(d, path):
    for k in path[:-1]:
        d = d[k]
    if isinstance(d, dict):
        d.pop(path[-1], None)
    else:
        del d[path[-1]]


@FUZZ
@given(edits=st.lists(st.tuples(st.sampled_from(_MANIFEST_PATHS), st.one_of(_SCALARS, st.just("<drop>"))),
                      min_size=1, max_size=3))
def test_a_mutated_manifest_loads_or_names_the_manifest(edits):
    with tempfile.TemporaryDirectory() as d:
        root = make_campaign(Path(d) / "c")
        manifest = copy.deepcopy(VALID)
        for path, value in edits:
            try:
                if value == "<drop>":
                    _drop(manifest, path)
                else:
                    _set(manifest, path, value)
            except (KeyError, IndexError, TypeError):
                continue  # an earlier edit removed or replaced the parent
        (root / "campaign.yaml").write_text(yaml.safe_dump(manifest))
        try:
            c = load_campaign(root)
        except InputError as err:
            assert "campaign.yaml" in str(err) or "scan.crg" in str(err), err
            return
        # accepted: then it is a usable campaign
        for s in c.road_sections():
            assert c.road_measurement(s) is not None


@FUZZ
@given(text=st.text(alphabet=st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=400))
def test_manifest_text_of_any_kind_is_refused_by_name(text):
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        (root / "campaign.yaml").write_text(text)
        try:
            load_campaign(root)
        except InputError as err:
            assert "campaign.yaml" in str(err)
        else:  # pragma: no cover - random text is never a valid manifest
            raise AssertionError("random text accepted as a manifest")


def _wft_text(n, rate, rng):
    cols = wft_columns(["left"])
    t = np.arange(n) / rate
    rows = [",".join(cols)] + [",".join([f"{t[i]:.6f}"] + [f"{v:.3f}" for v in rng.normal(size=len(cols) - 1)])
                               for i in range(n)]
    return rows


@FUZZ
@given(seed=st.integers(0, 2**16), ops=st.lists(st.tuples(
    st.sampled_from(["swap", "blank", "text", "cut", "drop_col", "dup_row", "nan", "header"]),
    st.integers(0, 10_000)), min_size=1, max_size=3))
def test_a_damaged_wheel_force_log_reads_right_or_names_the_file(seed, ops):
    rng = np.random.default_rng(seed)
    rows = _wft_text(300, 1000.0, rng)
    for op, k in ops:
        i = 1 + k % (len(rows) - 1) if len(rows) > 1 else 0
        if op == "swap" and len(rows) > 3:
            j = 1 + (i % (len(rows) - 2))
            rows[i], rows[j] = rows[j], rows[i]
        elif op == "blank":
            f = rows[i].split(",")
            f[k % len(f)] = ""
            rows[i] = ",".join(f)
        elif op == "text":
            f = rows[i].split(",")
            f[k % len(f)] = "x"
            rows[i] = ",".join(f)
        elif op == "cut":
            rows = rows[:i] + [rows[i][: len(rows[i]) // 2]]
        elif op == "drop_col":
            c = k % len(rows[0].split(","))
            rows = [",".join(v for j, v in enumerate(r.split(",")) if j != c) for r in rows]
        elif op == "dup_row":
            rows.insert(i, rows[i])
        elif op == "nan":
            f = rows[i].split(",")
            f[k % len(f)] = "nan"
            rows[i] = ",".join(f)
        elif op == "header":
            rows[0] = rows[0].replace("left_fz_N", "left_fz_kN")
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "log.csv"
        path.write_text("\n".join(rows) + "\n")
        try:
            df = read_wft_csv(path, ["left"], 1000.0, min_samples=50)
        except InputError as err:
            assert "log.csv" in str(err)
            return
        # accepted: every promise of the reader holds
        t = df["time_s"].to_numpy()
        assert np.all(np.diff(t) > 0) and np.isfinite(df.to_numpy(dtype=float)).all()
        assert math.isclose(1.0 / np.median(np.diff(t)), 1000.0, rel_tol=1e-3)
        assert list(df.columns)[: len(wft_columns(["left"]))] == wft_columns(["left"])


@FUZZ
@given(cut=st.floats(0.0, 1.0), flip=st.lists(st.integers(0, 10**9), max_size=4))
def test_a_damaged_opencrg_file_reads_or_names_the_file(cut, flip):
    with tempfile.TemporaryDirectory() as d:
        root = make_campaign(Path(d) / "c")
        raw = bytearray((root / "scan.crg").read_bytes())
        for k in flip:
            raw[k % len(raw)] ^= 0xFF
        raw = raw[: max(1, int(len(raw) * (1.0 - 0.5 * cut)))] if cut > 0.5 else raw
        bad = root / "bad.crg"
        bad.write_bytes(bytes(raw))
        try:
            g = read_crg(bad)
        except InputError as err:
            assert "bad.crg" in str(err)
            return
        assert isinstance(g, RoadGrid) and g.z.ndim == 2 and g.dx > 0 and g.dy > 0


@FUZZ
@given(shape=st.tuples(st.integers(0, 5), st.integers(0, 5)), dx=st.floats(allow_nan=True, allow_infinity=True),
       fill=st.sampled_from([0.0, np.nan, np.inf]), drop=st.sampled_from([None, "z_m", "modelled", "meta_json"]))
def test_a_malformed_grid_npz_loads_or_names_the_file(shape, dx, fill, drop):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "grid.npz"
        save_npz(RoadGrid(np.zeros((4, 3)), 0.001, 0.001, 0.0, 0.0), path)
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["z_m"] = np.full(shape, fill)
        if "modelled" in arrays:
            arrays["modelled"] = np.zeros(shape, dtype=bool)
        meta = json.loads(str(arrays["meta_json"]))
        meta["dx_m"] = dx
        arrays["meta_json"] = np.array(json.dumps(meta))
        if drop:
            arrays.pop(drop, None)
        np.savez(path, **arrays)
        try:
            g = load_npz(path)
        except InputError as err:
            assert "grid.npz" in str(err)
            return
        assert g.z.shape == shape and min(shape) >= 2 and g.dx > 0 and math.isfinite(g.dx)
        assert not np.isinf(g.z).any() and not np.isnan(g.z).all()
