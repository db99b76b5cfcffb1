"""Reading the per-job JSON records that tables are assembled from."""

from __future__ import annotations

import json
from pathlib import Path

from roadtex.errors import InputError


def read_json_records(paths, required, kind: str) -> list[dict]:
    """Load JSON files and check each holds the ``required`` keys.

    Raises
    ------
    InputError
        Naming the file and the first missing key (``kind`` says what the file should be).
    """
    out = []
    for p in paths:
        try:
            rec = json.loads(Path(p).read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(p, "file", f"not a readable {kind} JSON ({exc})") from exc
        if not isinstance(rec, dict):
            raise InputError(p, "file", f"a {kind} must be a JSON object, got {type(rec).__name__}")
        missing = [k for k in required if k not in rec]
        if missing:
            raise InputError(p, missing[0], f"missing from the {kind}")
        out.append(rec)
    return out
