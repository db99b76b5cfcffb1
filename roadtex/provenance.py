"""What produced a result: the config, its seed, the package versions and the git commit (table sidecars).

A thesis table's sidecar (``results/tables/<table>.json``, docs/formats.md)
lets a reader tell which study made the numbers without the run's log:

* ``config``: the validated config the workflow ran with (defaults filled in)
  and ``config_sha256``, the SHA-256 of its canonical JSON (sorted keys), so
  two tables from one configuration carry the same digest;
* ``seed``: the config's master seed;
* ``python`` and ``packages``: the interpreter and the installed version of
  every direct dependency in the workflow's ``pyproject.toml`` (its
  ``[project].dependencies``; the installed metadata of an editable install
  can be older) and of ``roadtex``;
* ``git``: the commit of the repository holding the workflow and whether its
  sources (``roadtex``, ``scripts``, ``workflow``, ``config``, the
  ``Snakefile``, ``pyproject.toml``, untracked files included) differ from it
  (``dirty``); ``null`` with the reason when there is no repository or no git
  (a release archive).

Nothing here is a timestamp or a path of its own (the config's paths are
the user's): the same code, config and environment give the same sidecar.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import re
import subprocess
import tomllib
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path

__all__ = ["SOURCES", "config_digest", "git_state", "package_versions", "provenance", "write_sidecar"]

#: Seconds a git query may take (a network file system can be slow; git itself is local).
_GIT_TIMEOUT_S = 20


def _canonical(config: Mapping) -> str:
    # No default=: a value JSON cannot hold is refused, not written as its repr.
    return json.dumps(config, sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_digest(config: Mapping) -> str:
    """SHA-256 of the config's canonical JSON."""
    return hashlib.sha256(_canonical(config).encode()).hexdigest()


def _pyproject(directory: Path) -> Path | None:
    for d in (directory, *directory.parents):
        if (d / "pyproject.toml").is_file():
            return d / "pyproject.toml"
    return None


def _requirement_name(req: str) -> str:
    return re.split(r"[\s\[<>=!~;]", req.strip(), maxsplit=1)[0]


def package_versions(directory: str | Path | None = None, distribution: str = "roadtex") -> dict[str, str | None]:
    """Installed versions of ``distribution`` and of its direct dependencies (None: not installed).

    The dependencies are those of the ``pyproject.toml`` at or above
    ``directory`` when there is one, else the installed metadata's
    (optional extras, the test tools, are left out either way).
    """
    names = {distribution}
    project = _pyproject(Path(directory)) if directory is not None else None
    if project is not None:
        with project.open("rb") as fh:
            deps = tomllib.load(fh).get("project", {}).get("dependencies", [])
        names.update(_requirement_name(r) for r in deps)
    else:
        try:
            requires = metadata.requires(distribution) or []
        except metadata.PackageNotFoundError:
            requires = []
        names.update(_requirement_name(r) for r in requires if "extra ==" not in r)
    out = {}
    for name in sorted(names, key=str.lower):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


#: The workflow's sources: a change in any of them (untracked files included) makes the state dirty.
SOURCES = ("roadtex", "scripts", "workflow", "config", "Snakefile", "pyproject.toml")


def git_state(directory: str | Path) -> dict:
    """``{"commit", "dirty"}`` of the git repository holding ``directory``, or ``{"commit": None, "reason"}``."""
    env = {**os.environ, "GIT_OPTIONAL_LOCKS": "0"}  # a status must not take the index lock of a running commit

    def git(*args):
        return subprocess.run(["git", "-C", str(directory), *args], capture_output=True, text=True,
                              timeout=_GIT_TIMEOUT_S, check=False, env=env)

    try:
        head = git("rev-parse", "HEAD")
        if head.returncode != 0:
            return {"commit": None, "reason": f"git rev-parse HEAD failed: {head.stderr.strip() or head.stdout.strip()}"}
        top = git("rev-parse", "--show-toplevel")
        status = git("-C", top.stdout.strip() or ".", "status", "--porcelain", "--", *SOURCES) \
            if top.returncode == 0 else top
    except (OSError, subprocess.TimeoutExpired) as err:
        return {"commit": None, "reason": f"git not available: {type(err).__name__}"}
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
    except (TypeError, ValueError) as err:
        raise ValueError(f"the config cannot be written as JSON: {err}") from err
    return {"config_sha256": digest, "seed": seed, "python": platform.python_version(),
            "packages": package_versions(directory), "git": git_state(directory), "config": json.loads(_canonical(config))}


def write_sidecar(record: Mapping, path: str | Path, *, table: str | None = None) -> Path:
    """Write a provenance record as JSON (``table``: the file it describes, added as ``table``)."""
    out = dict(record) if table is None else {"table": table, **record}
    path = Path(path)
    path.write_text(json.dumps(out, indent=1, sort_keys=False, allow_nan=False) + "\n")
    return path
