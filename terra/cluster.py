"""A Dask client for ``--scheduler``: connect to a scheduler, or start one on this machine.

Generic: it knows nothing of what the tasks compute. Dask is imported only when a client
is made, so nothing of Dask is loaded without ``--scheduler``. Any scheduler will do,
provided every worker runs the client's Python environment, terra included (README).

Every wait is bounded by :func:`timeout` (``TERRA_SCHEDULER_TIMEOUT``, default 30 s): the
connection, the scheduler's answer, its first worker, and, mid-run, a cluster left
without workers (:class:`Watch`). A bad ``--scheduler`` is one line naming it:

>>> describe("tcp://10.0.0.5:8786"), describe(LOCAL)
('tcp://10.0.0.5:8786', 'a local cluster')
>>> check_address("")
Traceback (most recent call last):
...
ValueError: --scheduler '': empty; allowed: a running scheduler's address such as tcp://host:8786, a scheduler file, or 'local'
"""

import contextlib
import json
import math
import os
import re
import sys
import threading
import time

#: ``--scheduler local``: a LocalCluster of one single-threaded worker per core.
LOCAL = "local"
#: How long to wait [s], unless ``TERRA_SCHEDULER_TIMEOUT`` says otherwise: for a
#: scheduler to answer, for its first worker, and for a worker when all have gone.
CONNECT_TIMEOUT = 30.0
TIMEOUT_VARIABLE = "TERRA_SCHEDULER_TIMEOUT"
#: Times a task that raised is tried again (a lost worker's tasks are rerun regardless).
RETRIES = 2
INSTALL = "pip install 'dask[distributed]' (it is pinned in environment.txt)"
ALLOWED = (f"a running scheduler's address such as tcp://host:8786, a scheduler file, "
           f"or '{LOCAL}'")
#: How often a waiting client asks the scheduler whether it still has workers [s].
POLL = 0.5
#: A scheduler file is a small JSON document; anything larger is not one [bytes].
SCHEDULER_FILE_MAX = 1 << 20

# scheme://host:port, host:port, [ipv6]:port; inproc:// addresses name no port
_ADDRESS = re.compile(r"^(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?"
                      r"(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+):(?P<port>\d{1,5})/?$")


def describe(address):
    return "a local cluster" if address == LOCAL else address


def _shown(address):
    return address if address and address.strip() == address else repr(address)


class Unavailable(ValueError):
    """The cluster could not go on: no worker, or no answer, for :func:`timeout` s."""


def refused(address, problem):
    """The one-line error of a ``--scheduler`` that cannot be used."""
    return ValueError(f"--scheduler {_shown(address)}: {problem}; allowed: {ALLOWED}")


def timeout():
    """The bound of every wait [s]: ``TERRA_SCHEDULER_TIMEOUT`` if set, else 30."""
    text = os.environ.get(TIMEOUT_VARIABLE, "").strip()
    if not text:
        return CONNECT_TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{TIMEOUT_VARIABLE} = {text!r} is not allowed; allowed: a number "
                         f"of seconds > 0 (default {CONNECT_TIMEOUT:g})")
    return value


def check_address(address):
    """What *address* names, checked without Dask: ``(LOCAL, None)``, ``("file", the
    address it holds)`` or ``("address", address)``; a ``ValueError`` for anything else
    (empty, a missing or malformed scheduler file, not an address)."""
    if address is None or not address.strip():
        raise refused(address, "empty")
    if address == LOCAL:
        return LOCAL, None
    if os.path.isdir(address):
        raise refused(address, "a folder, not a scheduler file")
    if os.path.exists(address):
        return "file", _read_scheduler_file(address)
    match = _ADDRESS.match(address)
    if address.startswith("inproc://") or (match and 0 < int(match["port"]) < 65536):
        return "address", address
    if "://" not in address and (os.sep in address or address.endswith(".json")):
        raise refused(address, "no such scheduler file")
    if "://" not in address and ":" not in address:
        raise refused(address, "no such scheduler file, nor an address (that has a port: "
                               "host:8786)")
    raise refused(address, "not a scheduler's address (scheme://host:port, the port "
                           "1-65535)")


def _read_scheduler_file(path):
    try:
        with open(path, "rb") as f:
            data = f.read(SCHEDULER_FILE_MAX + 1)
    except OSError as err:
        raise refused(path, f"the scheduler file cannot be read ({err.strerror or err})")
    problem = "not a scheduler file (JSON with the scheduler's \"address\", as `dask " \
              "scheduler --scheduler-file` writes it)"
    if len(data) > SCHEDULER_FILE_MAX:
        raise refused(path, problem)
    try:
        address = json.loads(data.decode("utf-8")).get("address")
    except (UnicodeDecodeError, ValueError, AttributeError):
        raise refused(path, problem) from None
    if not isinstance(address, str) or not address:
        raise refused(path, problem)
    return address


def _distributed():
    try:
        import distributed
    except ImportError:
        raise ValueError(f"--scheduler needs Dask's distributed scheduler: {INSTALL}") from None
    return distributed


def _probe(address, connect_to, seconds):
    """Open a Dask connection to *connect_to* and close it: a ``ValueError`` naming
    *address* unless a Dask scheduler answers within *seconds*.

    Dask bounds the TCP connection but not its handshake, so a peer that accepts and
    never answers (an HTTP server, the dashboard's port) would hold ``Client`` for
    ever. The probe runs in a thread of its own, with its own event loop (the caller's
    thread may have one running, as a notebook's does).
    """
    import asyncio

    from distributed.comm import CommClosedError, connect
    from distributed.security import Security

    outcome = {}

    # Dask gives up on a peer that refuses at *seconds* (OSError); the bound of its
    # handshake comes later, so that a refusal is never taken for a silent peer.
    margin = max(1.0, 0.25 * seconds)

    async def attempt():
        comm = await asyncio.wait_for(
            connect(connect_to, timeout=seconds, **Security().get_connection_args("client")),
            seconds + margin)
        await comm.close()

    def run():
        try:
            asyncio.run(attempt())
            outcome["ok"] = True
        except BaseException as err:  # noqa: BLE001 - reported below, in the caller
            outcome["error"] = err

    thread = threading.Thread(target=run, name="terra-scheduler-probe", daemon=True)
    thread.start()
    thread.join(seconds + margin + 5.0)  # the loop's own bound, and a margin to unwind
    err = outcome.get("error")
    if outcome.get("ok"):
        return
    if err is None or isinstance(err, (asyncio.TimeoutError, TimeoutError)):
        raise refused(address, f"something accepted the connection but did not answer as "
                               f"a Dask scheduler within {seconds:g} s (the dashboard's "
                               "port? a scheduler listens on 8786 by default)")
    if isinstance(err, CommClosedError):
        raise refused(address, "something accepted the connection and closed it without "
                               "answering as a Dask scheduler")
    if isinstance(err, OSError):
        raise refused(address, f"no Dask scheduler answered within {seconds:g} s "
                               f"({type(err).__name__}: {err})")
    raise refused(address, f"no Dask scheduler there ({type(err).__name__}: {err})")


@contextlib.contextmanager
def client(address, n_workers=None):
    """A ``distributed.Client`` for the ``with`` block, closed (with its cluster) after it.

    *address* is a scheduler's address (``tcp://host:8786``, ``host:8786``), the path of
    a scheduler file (``dask scheduler --scheduler-file``) or :data:`LOCAL`, which starts
    *n_workers* (default: one per core) worker processes of one thread each on 127.0.0.1.
    Anything else, and a scheduler that does not answer within :func:`timeout`, is a
    ``ValueError`` naming it. In the block, Dask's own connection attempts are bounded
    by :func:`timeout` too.
    """
    kind, named = check_address(address)
    seconds = timeout()
    distributed = _distributed()
    import dask  # with distributed: installed together

    cluster = None
    with dask.config.set({"distributed.comm.timeouts.connect": f"{seconds}s"}):
        if kind == LOCAL:
            cluster = distributed.LocalCluster(
                n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1,
                processes=True, host="127.0.0.1", dashboard_address=None,
                # no dashboard; its HTTP server (health checks) on a free port, not 8787
                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
            target = {"address": cluster}
        else:
            target = {"address": named if kind == "file" else address}
            _probe(address, target["address"], seconds)
        try:
            try:
                dask_client = distributed.Client(**target, timeout=seconds)
            except (OSError, TimeoutError) as err:
                raise refused(address, f"no Dask scheduler answered within {seconds:g} s "
                                       f"({type(err).__name__}: {err})") from None
            try:
                yield dask_client
            finally:
                dask_client.close()
        finally:
            if cluster is not None:
                cluster.close()


def wait_for_workers(dask_client, address, timeout_s=None):
    """Wait until the scheduler has a worker; a ``ValueError`` when none comes in time."""
    seconds = timeout() if timeout_s is None else timeout_s
    try:
        dask_client.wait_for_workers(1, timeout=seconds)
    except TimeoutError:
        raise ValueError(f"--scheduler {_shown(address)}: the scheduler has no workers after "
                         f"{seconds:g} s; start some with 'dask worker {address}'") from None
    return len(dask_client.scheduler_info(n_workers=-1)["workers"])


def worker_threads(dask_client):
    """Threads across the cluster's workers now: the tasks it runs at once."""
    workers = dask_client.scheduler_info(n_workers=-1)["workers"].values()
    return sum(int(w.get("nthreads", 1)) for w in workers) or 1


class Watch:
    """Bounds a client's waits for its tasks: once the cluster has had no worker (or the
    scheduler has not answered) for :func:`timeout` seconds, :meth:`check` raises
    :class:`Unavailable` naming *address*. Tasks may take as long as they take while some
    worker is there to run them.
    """

    def __init__(self, dask_client, address, seconds=None):
        self.client = dask_client
        self.address = address
        self.seconds = timeout() if seconds is None else seconds
        self._since = None        # when the cluster was first seen without workers
        self._next = 0.0

    def check(self):
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + POLL
        try:
            workers = len(self.client.nthreads())
        except (OSError, TimeoutError):
            workers = None
        if workers:
            self._since = None
            return
        if self._since is None:
            self._since = now
        if now - self._since >= self.seconds:
            what = "no worker" if workers == 0 else "a scheduler that does not answer"
            raise Unavailable(
                f"--scheduler {_shown(self.address)}: the cluster has had {what} for "
                f"{self.seconds:g} s while tasks were waiting; start workers with "
                f"'dask worker {self.address}', or wait longer with {TIMEOUT_VARIABLE}")

    def result(self, future):
        """``future.result()``, waiting only while the cluster can still compute it."""
        while True:
            try:
                return future.result(timeout=POLL)
            except TimeoutError:
                if future.done():     # done meanwhile (or it raised a TimeoutError itself)
                    return future.result()
                self.check()

    def bounded(self, future):
        """*future*, its ``result()`` waiting as :meth:`result` does."""
        return _Bounded(self, future)

    def completed(self, futures):
        """Yield *futures* as they finish (``distributed.as_completed`` on the client's
        loop), checking the cluster while none does."""
        from distributed import as_completed

        # on the client's loop: the default client may be another one (a notebook's, a
        # test's), whose loop stops when it is closed, and the wait would never end
        done = as_completed(futures, loop=self.client.loop)
        while not done.is_empty():
            batch = done.next_batch(block=False)
            if batch:
                yield from batch
                continue
            self.check()
            time.sleep(0.05)          # as as_completed's own wait: a condition with a cap


class _Bounded:
    def __init__(self, watch, future):
        self.watch, self.future = watch, future

    def result(self):
        return self.watch.result(self.future)


def note(text):
    print(f"terra: {text}", file=sys.stderr, flush=True)
