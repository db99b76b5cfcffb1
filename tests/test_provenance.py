"""Table sidecars: the config, its seed, the package versions and the git commit (roadtex/provenance.py)."""

import json
import shutil
from importlib import metadata

import numpy as np
import pytest

from roadtex.provenance import config_digest, git_state, package_versions, provenance, write_sidecar
from tests.conftest import REPO


def test_the_config_digest_ignores_key_order_and_sees_every_value():
    a = {"seed": 1, "friction": {"tg_C": -25.0, "speeds": [1, 2]}}
    b = {"friction": {"speeds": [1, 2], "tg_C": -25.0}, "seed": 1}
    assert config_digest(a) == config_digest(b)
    assert config_digest(a) != config_digest({**a, "friction": {"tg_C": -25.0, "speeds": [1, 3]}})
    assert len(config_digest(a)) == 64


def test_package_versions_are_the_installed_direct_dependencies():
    import tomllib

    versions = package_versions(REPO / "scripts")
    # Every dependency the project pins, whatever the (possibly older) installed metadata lists.
    pinned = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]
    for req in pinned:
        name = req.split("==")[0].strip()
        assert versions[name] == metadata.version(name), name
    assert versions["numpy"] == np.__version__
    for name in ("snakemake", "scipy", "pandas", "pybullet", "SurfaceTopography", "roadtex"):
        assert versions[name] == metadata.version(name)
    # The test tools are an extra, not what makes a table.
    assert "pytest" not in versions and "hypothesis" not in versions
    assert package_versions(distribution="no-such-distribution") == {"no-such-distribution": None}


@pytest.mark.skipif(shutil.which("git") is None or not (REPO / ".git").exists(), reason="needs git and a clone")
def test_git_state_of_the_repository_and_of_a_folder_outside_it(tmp_path):
    state = git_state(REPO / "scripts")
    assert len(state["commit"]) == 40
    outside = git_state(tmp_path)
    assert outside["commit"] is None and "rev-parse" in outside["reason"]


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_dirty_means_a_source_changed_not_a_result_written(tmp_path):
    import subprocess

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    git("init", "-q")
    (tmp_path / "roadtex").mkdir()
    (tmp_path / "roadtex" / "a.py").write_text("x = 1\n")
    (tmp_path / ".gitignore").write_text("results/\n")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "init")
    assert git_state(tmp_path)["dirty"] is False
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "table2.csv").write_text("a\n")  # results are not sources
    (tmp_path / "notes.txt").write_text("n\n")  # nor is a stray file outside the sources
    assert git_state(tmp_path)["dirty"] is False
    (tmp_path / "roadtex" / "b.py").write_text("y = 2\n")  # an untracked source is
    assert git_state(tmp_path)["dirty"] is True


def test_without_git_the_sidecar_says_so(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no git binary on the path
    assert git_state(REPO)["commit"] is None and "git not available" in git_state(REPO)["reason"]


def test_a_sidecar_names_config_seed_packages_and_commit(tmp_path):
    cfg = {"seed": 20240613, "vehicle": {"speeds_kmh": [5.0]}}
    record = provenance(cfg, tmp_path)
    assert record["seed"] == 20240613 and record["config"] == cfg
    assert record["config_sha256"] == config_digest(cfg)
    assert record["git"]["commit"] is None  # tmp_path is no repository: said, not invented
    path = write_sidecar(record, tmp_path / "table2.json", table="table2.csv")
    back = json.loads(path.read_text())
    assert back["table"] == "table2.csv" and back["packages"] == record["packages"]
    # The same inputs give the same bytes (no timestamps, no machine paths).
    again = write_sidecar(provenance(cfg, tmp_path), tmp_path / "again.json", table="table2.csv")
    assert again.read_bytes() == path.read_bytes()


@pytest.mark.parametrize("seed", [None, "1", 1.5, True])
def test_a_config_without_an_integer_seed_is_refused(tmp_path, seed):
    with pytest.raises(ValueError, match="seed"):
        provenance({"seed": seed}, tmp_path)
