"""Checking a results folder against the declared artefact schema (workflow/schemas/artefacts.yaml).

The declaration lists every kind of file the workflow writes under ``results/``
by a glob pattern, with what a healthy one holds: a table's columns (units in
their names), their value ranges and how many rows; a grid's arrays, their
dimensions and finite share; a JSON record's keys; a figure's size in pixels.
:func:`check_results` compares a finished run with it, so a stage that silently
drops a column, empties a table, writes NaN or a blank figure, or starts writing
a file nobody declared fails CI instead of passing it on.

Declaration fields (per entry of ``artefacts``)
-----------------------------------------------
``path``
    Glob relative to the working directory (``**`` for any depth).
``kind``
    ``csv``, ``parquet``, ``npz``, ``json``, ``png`` or ``text`` (any other file:
    Markdown, HTML, OpenCRG).
``optional``
    True: the config may not make it (default False: at least one file must match).
``min_rows``
    Least rows of a table (default 1).
``columns``
    Column name -> spec; a name in ``/.../`` is a regular expression matching a family
    of columns (at least one must exist). Spec: ``min``, ``max`` (finite values must lie
    within), ``finite`` (no NaN or inf at all), ``min_finite_fraction``, ``type``
    (``number``, the default, ``text``, ``bool`` or ``any``).
``arrays``
    NPZ array name -> ``ndim``, ``min_size``, ``min_finite_fraction``, ``min``, ``max``.
``keys``
    JSON object keys that must be present; ``values``: dotted key -> ``min``/``max``.
``min_width``, ``min_height``
    PNG size in pixels; ``min_bytes`` for any kind (default 1).
``contains``
    Text kinds: strings the file must contain.
``units``
    True: every numeric column's name ends in one of the top-level ``units.suffixes``
    (``_mm``, ``_N``, ``_pct``...) or is one of ``units.dimensionless`` (a count, a ratio,
    a friction coefficient), so no quantity reaches a table without its unit.

Top-level ``ignore``: globs of files that are not artefacts (logs, benchmarks, the
generated campaign, which its manifest validates).
"""

from __future__ import annotations

import json
import re
import struct
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import yaml

__all__ = ["ArtefactError", "check_file", "check_results", "load_declaration"]

KINDS = ("csv", "parquet", "npz", "json", "png", "text")
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class ArtefactError(ValueError):
    """The results do not match the declaration; ``problems`` lists each as 'file: what'."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        shown = "\n".join(f"  {p}" for p in problems[:40])
        more = f"\n  ... and {len(problems) - 40} more" if len(problems) > 40 else ""
        super().__init__(f"{len(problems)} artefact problem(s):\n{shown}{more}")


def load_declaration(path: str | Path) -> dict:
    """The declaration, its entries checked for known kinds and fields."""
    path = Path(path)
    decl = yaml.safe_load(path.read_text())
    if not isinstance(decl, dict) or not isinstance(decl.get("artefacts"), list):
        raise ValueError(f"{path}: artefacts: expected a list of entries")
    known = {"path", "kind", "optional", "min_rows", "columns", "arrays", "keys", "values", "min_width",
             "min_height", "min_bytes", "contains", "note", "units"}
    for k, e in enumerate(decl["artefacts"]):
        where = f"{path}: artefacts[{k}]"
        if not isinstance(e, dict) or "path" not in e or e.get("kind") not in KINDS:
            raise ValueError(f"{where}: expected a mapping with 'path' and 'kind' in {KINDS}, got {e!r}")
        extra = set(e) - known
        if extra:
            raise ValueError(f"{where} ({e['path']}): unknown fields {sorted(extra)}")
    return decl


def _glob_regex(pattern: str) -> str:
    """A glob as a regular expression: ``**`` any depth, ``*`` and ``?`` within one folder,
    ``[...]`` a character class."""
    out, i = [], 0
    while i < len(pattern):
        if pattern.startswith("**/", i):
            out.append("(?:.*/)?")
            i += 3
        elif pattern.startswith("**", i):
            out.append(".*")
            i += 2
        elif pattern[i] == "*":
            out.append("[^/]*")
            i += 1
        elif pattern[i] == "?":
            out.append("[^/]")
            i += 1
        elif pattern[i] == "[" and "]" in pattern[i + 1:]:
            j = pattern.index("]", i + 1)
            body = pattern[i + 1:j]
            # glob's [!...] is regex's [^...]; a class never matches the folder separator
            body = "^/" + body[1:] if body.startswith("!") else body
            out.append("[" + body.replace("\\", "\\\\") + "]")
            i = j + 1
        else:
            out.append(re.escape(pattern[i]))
            i += 1
    return "".join(out)


def _match(rel: str, pattern: str) -> bool:
    return re.fullmatch(_glob_regex(pattern), rel) is not None


def _range(values: np.ndarray, spec: Mapping, what: str) -> list[str]:
    out = []
    finite = values[np.isfinite(values)]
    frac = finite.size / values.size if values.size else 0.0
    if spec.get("finite") and finite.size < values.size:
        out.append(f"{what}: {values.size - finite.size} of {values.size} values not finite")
    if "min_finite_fraction" in spec and frac < float(spec["min_finite_fraction"]):
        out.append(f"{what}: finite fraction {frac:.3g} < {spec['min_finite_fraction']}")
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        if "min" in spec and lo < float(spec["min"]):
            out.append(f"{what}: minimum {lo:.6g} < {spec['min']}")
        if "max" in spec and hi > float(spec["max"]):
            out.append(f"{what}: maximum {hi:.6g} > {spec['max']}")
    elif values.size and ("min" in spec or "max" in spec):
        out.append(f"{what}: no finite value to check against its range")
    return out


def _unitless(df, units: Mapping) -> list[str]:
    import pandas as pd

    suffixes = tuple(units.get("suffixes") or ())
    plain = set(units.get("dimensionless") or ())
    regexes = [re.compile(x[1:-1]) for x in plain if x.startswith("/") and x.endswith("/")]
    # an all-empty column has no type to judge (a text column with nothing in it reads as float)
    bad = [c for c in df.columns
           if pd.api.types.is_numeric_dtype(df[c]) and not pd.api.types.is_bool_dtype(df[c]) and df[c].notna().any()
           and not str(c).endswith(suffixes) and c not in plain and not any(r.fullmatch(str(c)) for r in regexes)]
    return [f"column {c}: a number without a unit suffix (declare it dimensionless if it is)" for c in bad]


def _check_table(df, entry: Mapping, units: Mapping | None = None) -> list[str]:
    import pandas as pd

    out = _unitless(df, units or {}) if entry.get("units") else []
    if len(df) < int(entry.get("min_rows", 1)):
        out.append(f"{len(df)} rows, expected at least {entry.get('min_rows', 1)}")
    for name, spec in (entry.get("columns") or {}).items():
        spec = spec or {}
        if name.startswith("/") and name.endswith("/"):
            cols = [c for c in df.columns if re.fullmatch(name[1:-1], str(c))]
            if not cols:
                out.append(f"no column matches {name}")
        else:
            cols = [name] if name in df.columns else []
            if not cols:
                out.append(f"column {name} missing")
        for c in cols:
            s = df[c]
            kind = spec.get("type", "number")
            if kind == "any":
                continue
            if kind == "bool":
                if not pd.api.types.is_bool_dtype(s) and not s.dropna().isin([True, False]).all():
                    out.append(f"column {c}: expected booleans")
                continue
            if kind == "text":
                if pd.api.types.is_numeric_dtype(s) and not s.isna().all():
                    out.append(f"column {c}: expected text, found numbers")
                continue
            if not pd.api.types.is_numeric_dtype(s) or pd.api.types.is_bool_dtype(s):
                if s.isna().all():
                    values = np.full(len(s), np.nan)
                else:
                    out.append(f"column {c}: expected numbers, found {s.dtype}")
                    continue
            else:
                values = s.to_numpy(dtype=float)
            out += _range(values, spec, f"column {c}")
    return out


def _check_npz(path: Path, entry: Mapping) -> list[str]:
    out = []
    try:
        with np.load(path, allow_pickle=False) as z:
            for name, spec in (entry.get("arrays") or {}).items():
                spec = spec or {}
                if name not in z.files:
                    out.append(f"array {name} missing (has {sorted(z.files)})")
                    continue
                a = z[name]
                if "ndim" in spec and a.ndim != int(spec["ndim"]):
                    out.append(f"array {name}: {a.ndim}-D, expected {spec['ndim']}-D")
                if a.size < int(spec.get("min_size", 1)):
                    out.append(f"array {name}: {a.size} values, expected at least {spec.get('min_size', 1)}")
                if a.dtype.kind in "fiu":
                    out += _range(a.astype(float).ravel(), spec, f"array {name}")
    except (OSError, ValueError) as exc:
        out.append(f"not a readable NPZ ({exc})")
    return out


def _dotted(record, key: str):
    for part in key.split("."):
        if not isinstance(record, Mapping) or part not in record:
            raise KeyError(key)
        record = record[part]
    return record


def _check_json(path: Path, entry: Mapping) -> list[str]:
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        return [f"not readable JSON ({exc})"]
    out = []
    if entry.get("keys") and not isinstance(record, Mapping):
        return [f"expected a JSON object, got {type(record).__name__}"]
    out += [f"key {k} missing" for k in entry.get("keys") or [] if k not in record]
    for key, spec in (entry.get("values") or {}).items():
        try:
            v = _dotted(record, key)
        except KeyError:
            out.append(f"key {key} missing")
            continue
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            out.append(f"{key}: expected a number, got {v!r}")
            continue
        out += _range(np.asarray([float(v)]), spec, key)
    return out


def _png_size(path: Path) -> tuple[int, int]:
    with open(path, "rb") as fh:
        head = fh.read(24)
    if len(head) < 24 or head[:8] != _PNG_SIGNATURE or head[12:16] != b"IHDR":
        raise ValueError("not a PNG file")
    return struct.unpack(">II", head[16:24])


def check_file(path: str | Path, entry: Mapping, units: Mapping | None = None) -> list[str]:
    """Problems of one file against its declaration entry (empty: it matches); ``units`` is the
    declaration's top-level ``units`` block."""
    path = Path(path)
    out = []
    size = path.stat().st_size
    if size < int(entry.get("min_bytes", 1)):
        return [f"{size} bytes, expected at least {entry.get('min_bytes', 1)}"]
    kind = entry["kind"]
    if kind in ("csv", "parquet"):
        import pandas as pd

        try:
            df = pd.read_csv(path) if kind == "csv" else pd.read_parquet(path)
        except Exception as exc:  # any reader failure is the finding
            return [f"not a readable {kind} table ({type(exc).__name__}: {exc})"]
        out += _check_table(df, entry, units)
    elif kind == "npz":
        out += _check_npz(path, entry)
    elif kind == "json":
        out += _check_json(path, entry)
    elif kind == "png":
        try:
            w, h = _png_size(path)
        except (OSError, ValueError) as exc:
            return [str(exc)]
        if w < int(entry.get("min_width", 1)) or h < int(entry.get("min_height", 1)):
            out.append(f"{w} x {h} px, expected at least {entry.get('min_width', 1)} x {entry.get('min_height', 1)}")
    elif kind == "text":
        text = path.read_text(errors="replace")
        out += [f"does not contain {s!r}" for s in entry.get("contains") or [] if s not in text]
    return out


def check_results(workdir: str | Path, declaration: Mapping) -> dict[str, int]:
    """Check every file under ``workdir/results`` against ``declaration``.

    Every file must match a declared pattern (or an ``ignore`` one), every
    non-optional pattern must match at least one file, and each file must
    hold what its first matching entry declares.

    Returns
    -------
    dict
        Files checked per pattern.

    Raises
    ------
    ArtefactError
        Listing every problem found.
    """
    workdir = Path(workdir)
    entries = declaration["artefacts"]
    ignore = declaration.get("ignore") or []
    counts = {e["path"]: 0 for e in entries}
    problems = []
    for p in sorted((workdir / "results").rglob("*")):
        if not p.is_file() or p.name.startswith("."):
            continue
        rel = p.relative_to(workdir).as_posix()
        if any(_match(rel, g) for g in ignore):
            continue
        entry = next((e for e in entries if _match(rel, e["path"])), None)
        if entry is None:
            problems.append(f"{rel}: not declared in the artefact schema")
            continue
        counts[entry["path"]] += 1
        problems += [f"{rel}: {msg}" for msg in check_file(p, entry, declaration.get("units"))]
    for e in entries:
        if counts[e["path"]] == 0 and not e.get("optional"):
            problems.append(f"{e['path']}: no file matches (declared as always written)")
    if problems:
        raise ArtefactError(problems)
    return counts

