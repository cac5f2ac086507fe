"""Sweeps, maps and robustness suites on a Ray cluster (``--backend ray``, the optional extra
``ddarm[cluster]``).

The same jobs as the local process pool (:func:`ddarm.batch.jobs.run_jobs`) run as Ray tasks, one
CPU each. What travels to a worker is each point's resolved scenario (every override already
applied, its gains validated) and its law *by its spec*: a shipped law by name, a package's
by ``module:Class``, a law file by its absolute path, checked on arrival against the SHA-256
of the source the sweep was started with. So every node needs the same ddarm (checked before
any point runs), the packages a law imports, and a law file or model file at the same path
(a shared file system, or a copy).

A task whose worker process dies is retried once by Ray (``max_retries=1``); a second death
is a failed row (``error_kind: worker_died``), and a task that raises is a failed row too,
as on the local pool. The rows come back to this process, which writes the results file: a
cluster run loses nothing either.
"""

from __future__ import annotations

import logging
import os
import pickle
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import ddarm
from ddarm.errors import ClusterError, InputError

#: How long the first task may wait for a worker before the cluster is called unusable [s].
PREFLIGHT_TIMEOUT_S = 300.0


def _ray() -> Any:
    try:
        import ray  # lazy: defers ray
    except ImportError:
        raise InputError(
            "--backend ray: Ray is not installed; install the extra: pip install 'ddarm[cluster]'"
        ) from None
    return ray


def check(address: str | None) -> None:
    """Refuse at once a cluster that cannot be used: Ray not installed (exit 2), a malformed
    ``address`` (exit 2) or one where nothing answers (exit 1)."""
    ray = _ray()
    where = None if ray.is_initialized() else _target(address)
    if where is not None:
        _reachable(*where)


@contextmanager
def connected(address: str | None) -> Iterator[Any]:
    """The ``ray`` module, connected to the cluster at ``address`` (None: the one
    ``RAY_ADDRESS`` names, else a local one), and disconnected after, unless the caller had
    connected already."""
    ray = _ray()
    if ray.is_initialized():
        yield ray
        return
    where = _target(address)
    if where is not None:
        _reachable(where[0], where[1])

    os.environ.setdefault("RAY_BACKEND_LOG_LEVEL", "error")  # not its retries' every line
    said: dict[str, BaseException] = {}

    def init() -> None:  # in a thread: Ray retries an address that answers wrongly for minutes
        try:
            ray.init(address=address, logging_level=logging.ERROR, log_to_driver=False,
                     include_dashboard=False)  # fmt: skip
        except BaseException as exc:  # ConnectionError, an authentication failure, …
            said["error"] = exc

    named = f"{where[0]} ({where[1]})" if where else "the one ray.init() finds, or a new local one"
    trying = threading.Thread(target=init, name="ray.init", daemon=True)
    deadline = connect_deadline_s()
    trying.start()
    trying.join(deadline)
    if trying.is_alive():
        raise ClusterError(
            f"the Ray cluster at {named} did not take the connection in {deadline:g} s (is it a "
            f"Ray head's GCS port, reachable at the address it advertises? {DEADLINE_ENV} sets "
            "how long to wait)"
        )
    if "error" in said:
        raise ClusterError(f"cannot connect to the Ray cluster at {named}: {said['error']}")
    try:
        yield ray
    finally:
        ray.shutdown()


#: How long connecting to a cluster may take before it is called unusable [s], unless the
#: environment variable :data:`DEADLINE_ENV` says otherwise.
CONNECT_DEADLINE_S = 30.0
DEADLINE_ENV = "DDARM_CLUSTER_CONNECT_S"


def connect_deadline_s() -> float:
    """:data:`CONNECT_DEADLINE_S`, or the seconds ``DDARM_CLUSTER_CONNECT_S`` gives."""

    text = os.environ.get(DEADLINE_ENV, "").strip()
    if not text:
        return CONNECT_DEADLINE_S
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value < float("inf"):
        raise InputError(f"{DEADLINE_ENV}={text!r}: expected a number of seconds above 0")
    return value


def _target(address: str | None) -> tuple[str, str] | None:
    """The address Ray will connect to and where it came from, as ``ray.init`` finds it:
    ``address``, else ``RAY_ADDRESS``, else the last cluster started on this machine (Ray's
    ``ray_current_cluster`` file); None: Ray starts a local instance."""

    if address is not None:
        return address, "--address"
    env = os.environ.get("RAY_ADDRESS", "").strip()
    if env and env not in ("auto", "local"):
        return env, "RAY_ADDRESS"
    temp = os.environ.get("RAY_TMPDIR") or tempfile.gettempdir()
    current = Path(temp) / "ray" / "ray_current_cluster"
    if env == "local" or not current.is_file():
        return None
    text = current.read_text(errors="replace").strip()
    return (text, f"the last cluster started on this machine, named in {current}") if text else None


#: How long a cluster's address may take to answer a connection [s].
CONNECT_TIMEOUT_S = 10.0


def _reachable(address: str, source: str = "--address") -> None:
    """Refuse an address that is not ``HOST:PORT`` (exit 2) or where nothing listens (exit
    1), at once: Ray itself would retry it for minutes. ``source`` says where it came from."""

    if address.startswith("ray://"):
        return  # a Ray Client address: Ray reports its own failure
    host, _, port = address.rpartition(":")
    if not host or not (port.isascii() and port.isdigit()) or not 0 < int(port) < 65536:
        raise InputError(f"{source} {address}: expected HOST:PORT (the cluster head's GCS port)")
    try:
        with socket.create_connection(
            (host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S
        ) as conn:
            reply = _http2_reply(conn)
    except OSError as exc:
        raise ClusterError(
            f"{address} ({source}): no Ray cluster answers there ({exc.strerror or exc}); "
            "start one with `ray start --head`, or give its head's address with --address"
        ) from None
    if reply is not None and not _is_http2_settings(reply):
        shown = reply[:40].decode("ascii", errors="replace").splitlines()
        said = f"it answered {shown[0]!r}" if shown and shown[0].strip() else "it hung up"
        raise ClusterError(
            f"{address} ({source}): something listens there, but it is not a Ray cluster: "
            f"a Ray head's GCS port speaks gRPC (HTTP/2), and {said}; give the head's GCS "
            "port (`ray start --head` prints it, 6379 by default) with --address"
        )


#: How long a listener may take to answer the HTTP/2 greeting before it is left to Ray [s].
PROBE_TIMEOUT_S = 3.0
#: HTTP/2's client connection preface and an empty SETTINGS frame (RFC 9113 §3.4, §6.5).
_HTTP2_GREETING = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"


def _http2_reply(conn: Any) -> bytes | None:
    """What the listener on ``conn`` answers HTTP/2's greeting with (b"": it hung up), or
    None where it is silent or the check does not apply (Ray over TLS answers a handshake,
    not a greeting): a gRPC server (a Ray head's GCS) answers with its SETTINGS frame."""

    if os.environ.get("RAY_USE_TLS", "").strip() not in ("", "0"):
        return None
    conn.settimeout(PROBE_TIMEOUT_S)
    got = b""
    try:
        conn.sendall(_HTTP2_GREETING)
        while len(got) < 9:
            chunk = conn.recv(9 - len(got))
            if not chunk:
                break
            got += chunk
    except TimeoutError:
        return got or None
    except OSError:  # reset on the greeting: not a server that speaks HTTP/2
        pass
    return got


def _is_http2_settings(reply: bytes) -> bool:
    """Whether ``reply`` starts with an HTTP/2 frame header of a SETTINGS frame (type 4, on
    stream 0)."""
    return len(reply) == 9 and reply[3] == 0x04 and reply[5:9] == b"\x00\x00\x00\x00"


def _versions() -> tuple[str, str]:
    return ddarm.__version__, ".".join(map(str, sys.version_info[:2]))


def _preflight(ray: Any, asked: Any) -> None:
    """Refuse a cluster whose workers cannot run this ddarm (``asked``: the task that asked a
    worker its versions), before any row is taken."""
    here = _versions()
    try:
        there = ray.get(asked, timeout=PREFLIGHT_TIMEOUT_S)
    except ray.exceptions.GetTimeoutError:
        raise ClusterError(
            f"no worker of the Ray cluster took a task in {PREFLIGHT_TIMEOUT_S:.0f} s "
            f"(its resources: {ray.cluster_resources()})"
        ) from None
    except ray.exceptions.RayError as exc:
        raise ClusterError(f"the Ray cluster's workers cannot run ddarm: {exc}") from None
    if tuple(there) != here:
        raise ClusterError(
            f"the Ray cluster's workers run ddarm {there[0]} on Python {there[1]}, this process "
            f"ddarm {here[0]} on Python {here[1]}: install the same on every node"
        )


def call_job(fn: Callable[..., dict[str, Any]], args: bytes) -> dict[str, Any]:
    """Run a job on a worker (a Ray task's or a local pool's). Its arguments arrive pickled
    and are unpickled here, so that a law the worker cannot find again (or finds changed)
    fails as the job's own error, with its message, not as a dead worker or Ray's system
    error around the unpickling."""

    return fn(*pickle.loads(args))


def run_jobs(
    jobs: Mapping[int, tuple[Callable[..., dict[str, Any]], tuple[Any, ...]]],
    workers: int | None,
    record: Callable[[int, dict[str, Any]], None],
    fail: Callable[[int, str, str], None],
    address: str | None,
    died: str,
) -> None:
    """Run the ``jobs`` as tasks on the cluster, at most ``workers`` in flight (None: twice
    its CPUs), recording each row in this process as its task finishes; a job whose worker
    died twice is ``fail``-ed with the kind ``died`` (see :func:`ddarm.batch.jobs.run_jobs`)."""
    if not jobs:
        return
    with connected(address) as ray:
        asked = ray.remote(num_cpus=1, max_retries=1)(_versions).remote()
        task = ray.remote(num_cpus=1, max_retries=1, retry_exceptions=False)(call_job)
        cap = workers or max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
        queue = list(jobs)
        flight: dict[Any, int] = {}
        checked = False
        # an interrupt leaves the tasks in flight to ray.shutdown(), which ends them
        while queue or flight:
            while queue and len(flight) < cap:
                i = queue.pop(0)
                fn, args = jobs[i]
                flight[task.remote(fn, pickle.dumps(args))] = i
            if not checked:  # the first points start meanwhile: the workers warm up
                _preflight(ray, asked)
                checked = True
            ready, _ = ray.wait(list(flight), num_returns=1)
            for ref in ready:
                i = flight.pop(ref)
                try:
                    row = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:  # the job's own error
                    cause = exc.cause if isinstance(exc.cause, BaseException) else exc
                    fail(i, f"{type(cause).__name__}: {cause}", "raised")
                except ray.exceptions.RayError as exc:  # its worker or node died, twice
                    fail(i, f"its Ray worker died twice ({type(exc).__name__})", died)
                else:
                    record(i, row)


@contextmanager
def local_head(num_cpus: int = 2, timeout_s: float = 180.0) -> Iterator[str]:
    """A throwaway Ray cluster on this machine, its head's ``HOST:PORT``: ``ray start --head
    --block --node-ip-address 127.0.0.1`` with ``num_cpus``, a fresh authentication token set
    in this process's ``RAY_AUTH_TOKEN`` while it lasts (Ray starts clusters with token
    authentication on). Stopped after, with every process it started and no other Ray's: what
    the tests and ``benchmarks/bench_sweep.py`` run on."""

    ray_cli = Path(sys.executable).parent / "ray"
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = int(sock.getsockname()[1])
    if not ray_cli.is_file():  # not beside this interpreter: the one on PATH
        found = shutil.which("ray")
        if found is None:
            raise ClusterError("no `ray` command beside this Python or on PATH: pip install ray")
        ray_cli = Path(found)
    old = os.environ.get("RAY_AUTH_TOKEN")
    cmd = [str(ray_cli), "start", "--head", "--block", "--node-ip-address", "127.0.0.1",
           "--port", str(port), f"--num-cpus={num_cpus}", "--include-dashboard=false",
           "--disable-usage-stats"]  # fmt: skip
    # what the head prints, read for its start; closed and removed in the finally below
    log = tempfile.NamedTemporaryFile(prefix="ddarm-ray-", suffix=".log", delete=False)  # noqa: SIM115
    head = None
    address = f"127.0.0.1:{port}"
    try:
        os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(16)
        head = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        deadline = time.monotonic() + timeout_s
        said = ""
        while "Ray runtime started" not in said:  # its head and raylet are up
            said = Path(log.name).read_text(errors="replace")
            if head.poll() is not None:
                raise ClusterError(f"`ray start --head` exited {head.returncode}: {said[-2000:]}")
            if time.monotonic() > deadline:
                raise ClusterError(f"the local Ray head did not start in {timeout_s:.0f} s")
            time.sleep(0.2)
        yield address
    finally:
        if head is not None and head.poll() is None:
            head.send_signal(signal.SIGTERM)  # ray start --block stops what it started
            try:
                head.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(head.pid, signal.SIGKILL)
                head.wait()
        log.close()
        Path(log.name).unlink(missing_ok=True)
        if old is None:
            os.environ.pop("RAY_AUTH_TOKEN", None)
        else:
            os.environ["RAY_AUTH_TOKEN"] = old
