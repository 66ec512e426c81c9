"""Shared pytest fixtures."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import pytest
from slurm_cluster import SlurmCluster, SlurmHarnessError, single_node_slurm


@pytest.fixture(scope="session")
def slurm_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[SlurmCluster]:
    """A real single-node SLURM (partition ``debug``), started once per session on first
    use and stopped at the end. Fails (not skips) when SLURM is missing or does not come
    up: run ``make slurm-deps`` first, or deselect with ``-m "not slurm"``."""
    workdir = tmp_path_factory.mktemp("slurm-cluster")
    with contextlib.ExitStack() as stack:
        try:
            cluster = stack.enter_context(single_node_slurm(workdir))
        except SlurmHarnessError as exc:
            pytest.fail(f"single-node SLURM unavailable: {exc}", pytrace=False)
        yield cluster
