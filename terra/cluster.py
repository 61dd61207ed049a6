"""A Dask client for ``--scheduler``: connect to a scheduler, or start one on this machine.

Generic: it knows nothing of what the tasks compute. Dask is imported only when a client
is made, so nothing of Dask is loaded without ``--scheduler``. Any scheduler will do,
provided every worker runs the client's Python environment, terra included (README).

>>> describe("tcp://10.0.0.5:8786"), describe(LOCAL)
('tcp://10.0.0.5:8786', 'a local cluster')
"""

import contextlib
import os
import sys

#: ``--scheduler local``: a LocalCluster of one single-threaded worker per core.
LOCAL = "local"
#: How long to wait for a scheduler to answer [s].
CONNECT_TIMEOUT = 30.0
#: Times a task that raised is tried again (a lost worker's tasks are rerun regardless).
RETRIES = 2
INSTALL = "pip install 'dask[distributed]' (it is pinned in environment.txt)"


def describe(address):
    return "a local cluster" if address == LOCAL else address


def _distributed():
    try:
        import distributed
    except ImportError:
        raise ValueError(f"--scheduler needs Dask's distributed scheduler: {INSTALL}") from None
    return distributed


@contextlib.contextmanager
def client(address, n_workers=None):
    """A ``distributed.Client`` for the ``with`` block, closed (with its cluster) after it.

    *address* is a scheduler's address (``tcp://host:8786``, ``host:8786``), the path of
    a scheduler file (``dask scheduler --scheduler-file``) or :data:`LOCAL`, which starts
    *n_workers* (default: one per core) worker processes of one thread each on 127.0.0.1.
    A scheduler that does not answer within :data:`CONNECT_TIMEOUT` is a ``ValueError``
    naming it.
    """
    distributed = _distributed()
    cluster = None
    if address == LOCAL:
        cluster = distributed.LocalCluster(
            n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
            host="127.0.0.1", dashboard_address=None,
            # no dashboard; its HTTP server (health checks) on a free port, not 8787
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
        target = {"address": cluster}
    elif os.path.isfile(address):
        target = {"scheduler_file": address}
    else:
        target = {"address": address}
    try:
        try:
            dask_client = distributed.Client(**target, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as err:
            raise ValueError(
                f"--scheduler {address}: no Dask scheduler answered within "
                f"{CONNECT_TIMEOUT:g} s ({type(err).__name__}: {err}); allowed: a running "
                "scheduler's address such as tcp://host:8786, a scheduler file, or "
                f"'{LOCAL}'") from None
        try:
            yield dask_client
        finally:
            dask_client.close()
    finally:
        if cluster is not None:
            cluster.close()


def wait_for_workers(dask_client, address, timeout=CONNECT_TIMEOUT):
    """Wait until the scheduler has a worker; a ``ValueError`` when none comes in time."""
    try:
        dask_client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise ValueError(f"--scheduler {address}: the scheduler has no workers after "
                         f"{timeout:g} s; start some with 'dask worker {address}'") from None
    return len(dask_client.scheduler_info(n_workers=-1)["workers"])


def worker_threads(dask_client):
    """Threads across the cluster's workers now: the tasks it runs at once."""
    workers = dask_client.scheduler_info(n_workers=-1)["workers"].values()
    return sum(int(w.get("nthreads", 1)) for w in workers) or 1


def note(text):
    print(f"terra: {text}", file=sys.stderr, flush=True)
