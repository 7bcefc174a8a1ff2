"""Fixtures for the campaign tests: the repository's campaign files and one shared Dask cluster of processes."""

from __future__ import annotations

from pathlib import Path

import pytest

CAMPAIGNS = Path(__file__).resolve().parents[2] / "campaigns"
# the [campaign] table of the small test campaigns (the seed's approach, 35 s, success: no Riccati fallback); ends
# inside [campaign], so a test can add sampling keys before its own tables
APPROACH_HEAD = """
[campaign]
name = "t"
scenario = "b747-approach"
duration_s = 35.0
success = "riccati_fallbacks == 0"
"""


@pytest.fixture(scope="module")
def dask_client():
    """A LocalCluster like the default one (2 processes, 1 thread each), shared by a module's tests."""
    import logging

    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


def write(tmp: Path, text: str, name: str = "c.toml") -> Path:
    p = tmp / name
    p.write_text(text)
    return p
