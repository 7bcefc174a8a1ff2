"""The campaign's own Dask cluster admits only its own client (issue 13, group 4), and the output folder's lock is
race-free when campaigns start at once on a stale lock (group 5: 11 of 60 trials took it twice)."""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path

import pytest

from ftgc_codegen.campaign.runner import _client, check_scheduler_address
from ftgc_codegen.campaign.store import FolderLock
from ftgc_codegen.errors import FtgcError

_INTRUDER = """
import sys
from dask.distributed import Client
from distributed.security import Security
sec = Security.temporary() if sys.argv[2] == "foreign-ca" else None
try:
    with Client(sys.argv[1], timeout="5s", security=sec) as c:
        c.submit(sum, [1, 2]).result(timeout=10)  # what an intruder would do: run code on the workers
    print("attached")
except Exception as exc:  # any refusal will do; which one depends on the transport
    print(type(exc).__name__)
"""


def _attach(address: str, security: str = "none") -> str:
    """An intruder's client in a process of its own: Dask's client can deadlock in its own close after a refused
    handshake (seen 3 times in CI-like runs), which must not hang the test. Only a finished task is "attached"."""
    try:
        p = subprocess.run([sys.executable, "-c", _INTRUDER, address, security], capture_output=True, text=True,
                           timeout=60)
    except subprocess.TimeoutExpired:
        return "hung without running anything"
    out = p.stdout.strip().splitlines()
    return out[-1] if out else f"exit {p.returncode}"


def test_the_intruder_attaches_to_an_open_cluster() -> None:
    """The negative control of the test below: the same intruder runs its task on a plain-TCP cluster."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://", host="127.0.0.1",
                      dashboard_address=None) as open_cluster:
        assert _attach(open_cluster.scheduler_address) == "attached"


def test_the_projects_cluster_refuses_clients_without_its_credentials() -> None:

    client, cluster = _client(None, 1, 15.0)
    try:
        addr = cluster.scheduler_address
        assert addr.startswith("tls://127.0.0.1:")
        assert client.submit(sum, [1, 2]).result(timeout=30) == 3  # its own client works
        assert _attach(addr) != "attached"  # no credentials
        assert _attach(addr.replace("tls://", "tcp://")) != "attached"  # plain TCP to the TLS port
        assert _attach(addr, "foreign-ca") != "attached"  # TLS, but credentials of another CA
        # its HTTP server (loopback) shows nothing but /health: no dashboard, no task or worker state
        import urllib.error
        import urllib.request

        port = cluster.scheduler.http_server.port
        for page, ok in (("health", True), ("status", False), ("json/counts.json", False), ("info/main/workers.html",
                                                                                           False)):
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/{page}", timeout=10) as r:
                    assert ok and r.status == 200, page
            except urllib.error.HTTPError as exc:
                assert not ok and exc.code == 404, (page, exc.code)
    finally:
        client.close()
        cluster.close()


@pytest.mark.parametrize("address", ["notanaddress", "tcp://", "tcp://127.0.0.1", "tcp://127.0.0.1:99999",
                                     "http://127.0.0.1:8786", "tcp://127.0.0.1:8786/x", ""])
def test_a_scheduler_address_is_checked_before_any_work(address: str) -> None:
    with pytest.raises(FtgcError, match="is not a scheduler address; give"):
        check_scheduler_address(address)


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "tls://10.0.0.5:8786", "localhost:8786",
                                     "tls://[::1]:8786", "tcp://sched.example.org:1"])
def test_scheduler_addresses_that_are_addresses_pass(address: str) -> None:
    assert check_scheduler_address(address) == address


def test_campaigns_started_at_once_on_a_stale_lock_take_it_once(tmp_path: Path) -> None:
    """Four starts at once (threads: the lock is per open file, so threads contend as processes do), 60 rounds."""
    from ftgc_codegen.campaign.adapter import CampaignError

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()  # a pid that has exited: the stale owner
    for _ in range(60):
        (tmp_path / ".campaign.lock").write_text(dead)
        start, wins, done = threading.Barrier(4), [], threading.Condition()

        def contend(start: threading.Barrier = start, wins: list = wins, done: threading.Condition = done) -> None:
            start.wait()
            try:
                with FolderLock(tmp_path):
                    with done:
                        wins.append(1)
                        done.notify_all()
                        # hold it until every other start has tried (a fixed 20 ms hold let a thread that the
                        # loaded machine scheduled late take the lock after it was released, a legal second win)
                        done.wait_for(lambda: len(wins) == 4, timeout=10.0)
            except CampaignError:
                with done:
                    wins.append(0)
                    done.notify_all()

        threads = [threading.Thread(target=contend) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert sorted(wins) == [0, 0, 0, 1]


def test_the_lock_is_refused_with_the_owners_pid_and_released_on_exit(tmp_path: Path) -> None:
    from ftgc_codegen.campaign.adapter import CampaignError

    with FolderLock(tmp_path):
        holder = subprocess.run([sys.executable, "-c", "from pathlib import Path\n"
                                 "from ftgc_codegen.campaign.store import FolderLock\n"
                                 f"FolderLock(Path({str(tmp_path)!r})).__enter__()"], capture_output=True, text=True)
        assert f"is in use by campaign process {__import__('os').getpid()}" in holder.stderr
    with FolderLock(tmp_path):  # released: taken again
        pass
    with pytest.raises(CampaignError):
        with FolderLock(tmp_path), FolderLock(tmp_path):  # two holders in one process are refused too
            pass
