"""What produced a result: the config, its seed, the package versions and the git commit (table sidecars).

A thesis table's sidecar (``results/tables/<table>.json``, docs/formats.md)
lets a reader tell which study made the numbers without the run's log:

* ``config``: the validated config the workflow ran with (defaults filled in)
  and ``config_sha256``, the SHA-256 of its canonical JSON (sorted keys), so
  two tables from one configuration carry the same digest;
* ``seed``: the config's master seed;
* ``python`` and ``packages``: the interpreter and the installed version of
  every direct dependency of the ``roadtex`` distribution (its metadata's
  requirements, so the list follows ``pyproject.toml``) and of ``roadtex``;
* ``git``: the commit of the repository holding the workflow and whether its
  tracked files differed from it (``dirty``); ``null`` with the reason when
  there is no repository or no git (a release archive).

Nothing here is a timestamp or a path of its own (the config's paths are
the user's): the same code, config and environment give the same sidecar.
"""

from __future__ import annotations

import hashlib
import json
import platform
import re
import subprocess
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path

__all__ = ["config_digest", "git_state", "package_versions", "provenance", "write_sidecar"]

#: Seconds a git query may take (a network file system can be slow; git itself is local).
_GIT_TIMEOUT_S = 20


def _canonical(config: Mapping) -> str:
    return json.dumps(config, sort_keys=True, separators=(",", ":"), allow_nan=False, default=str)


def config_digest(config: Mapping) -> str:
    """SHA-256 of the config's canonical JSON."""
    return hashlib.sha256(_canonical(config).encode()).hexdigest()


def package_versions(distribution: str = "roadtex") -> dict[str, str | None]:
    """Installed versions of ``distribution`` and of its direct requirements (None: not installed)."""
    try:
        requires = metadata.requires(distribution) or []
    except metadata.PackageNotFoundError:
        return {distribution: None}
    names = {distribution}
    for req in requires:
        if "extra ==" in req:  # optional extras (the test tools) are not what made a table
            continue
        names.add(re.split(r"[\s\[<>=!~;]", req, maxsplit=1)[0])
    out = {}
    for name in sorted(names, key=str.lower):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def git_state(directory: str | Path) -> dict:
    """``{"commit", "dirty"}`` of the git repository holding ``directory``, or ``{"commit": None, "reason"}``."""
    def git(*args):
        return subprocess.run(["git", "-C", str(directory), *args], capture_output=True, text=True,
                              timeout=_GIT_TIMEOUT_S, check=False)

    try:
        head = git("rev-parse", "HEAD")
    except (OSError, subprocess.TimeoutExpired) as err:
        return {"commit": None, "reason": f"git not available: {err}"}
    if head.returncode != 0:
        return {"commit": None, "reason": f"not a git repository: {head.stderr.strip() or head.stdout.strip()}"}
    status = git("status", "--porcelain", "--untracked-files=no")
    dirty = None if status.returncode != 0 else bool(status.stdout.strip())
    return {"commit": head.stdout.strip(), "dirty": dirty}


def provenance(config: Mapping, directory: str | Path) -> dict:
    """The sidecar record of a result made with ``config`` by the workflow in ``directory``.

    Raises
    ------
    ValueError
        If the config has no integer ``seed`` or cannot be written as JSON.
    """
    seed = config.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ValueError(f"config seed must be an integer, got {seed!r}")
    try:
        digest = config_digest(config)
    except ValueError as err:
        raise ValueError(f"the config cannot be written as JSON: {err}") from err
    return {"config_sha256": digest, "seed": seed, "python": platform.python_version(),
            "packages": package_versions(), "git": git_state(directory), "config": json.loads(_canonical(config))}


def write_sidecar(record: Mapping, path: str | Path, *, table: str | None = None) -> Path:
    """Write a provenance record as JSON (``table``: the file it describes, added as ``table``)."""
    out = dict(record) if table is None else {"table": table, **record}
    path = Path(path)
    path.write_text(json.dumps(out, indent=1, sort_keys=False, allow_nan=False) + "\n")
    return path
