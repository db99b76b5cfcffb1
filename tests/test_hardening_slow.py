"""Determinism and interruption of the whole workflow on the test config (slow: three to four
full runs, 12-20 minutes; `pytest -m slow`, and bench/hardening_bench.py runs the same and
records the figures in docs/performance.md)."""

import pytest

from tests.workflow_runs import REPO, differences, interrupted_run, run_study, table_digests

pytestmark = [pytest.mark.slow, pytest.mark.workflow]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    work = tmp_path_factory.mktemp("j2")
    run_study(work, 2)
    return work, table_digests(work)


def test_tables_are_byte_identical_with_one_or_two_jobs_and_on_a_second_run(reference, tmp_path):
    work, digests = reference
    assert len(digests) > 30
    run_study(tmp_path / "j1", 1)
    assert differences(digests, table_digests(tmp_path / "j1")) == []
    run_study(tmp_path / "again", 2)
    assert differences(digests, table_digests(tmp_path / "again")) == []


def test_a_run_killed_during_the_vehicle_jobs_resumes_to_the_same_tables(reference, tmp_path):
    _, digests = reference
    info = interrupted_run(tmp_path / "killed")
    # the kill hit jobs mid-write: Snakemake marked their outputs incomplete, and the resume redid them
    assert info["incomplete_marked"], info
    assert differences(digests, table_digests(tmp_path / "killed")) == []


def test_the_test_config_through_the_fake_cluster_gives_the_same_tables(reference, tmp_path):
    _, digests = reference
    run_study(tmp_path / "cluster", 2, "--profile", str(REPO / "profiles" / "fakecluster"))
    assert differences(digests, table_digests(tmp_path / "cluster")) == []
