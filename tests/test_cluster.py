"""Sweeps on a Ray cluster (issue 14, part 5): ``--backend ray --address HOST:PORT`` runs the
same points as Ray tasks, and its rows equal the local backend's bit for bit; a worker that
dies is retried once, then its point is a failed row; a law that raises is a failed row; what
travels is the resolved scenario, its law by its spec (checked against the source it was
started with); a wrong address or a missing cluster is a clear error at once.

The cluster is a real one: a local Ray head started with ``ray start --head
--node-ip-address 127.0.0.1`` (:func:`ddarm.batch.cluster.local_head`: token authentication on, as
Ray now starts clusters), stopped after the module."""

from __future__ import annotations

import json
import os
import pickle
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ddarm.batch.cluster import local_head
from ddarm.batch.jobs import Backend
from ddarm.batch.rows import Results
from ddarm.batch.sweep import sweep
from ddarm.cli.app import app
from ddarm.control.registry import LawError, resolve_law
from ddarm.scenario import load_scenario

SCENARIO = "ch6_fig6_1_proportional"
GRID = "controller.gains.k_fp=0:0.75:4"
SETS = ["--set", "duration_s=0.6"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def cluster():
    """HOST:PORT of a two-CPU Ray head on this machine, with its token in this process's
    environment (as a user connecting to it would have it)."""
    with local_head(num_cpus=2) as address:
        yield address


def _sweep(tmp_path: Path, name: str, *extra: str) -> tuple[list[dict], list[str]]:
    results = tmp_path / f"{name}.jsonl"
    args = ["sweep", SCENARIO, "--grid", GRID, *SETS, "--no-figures", "--results", str(results),
            "--json", *extra]  # fmt: skip
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout), results.read_text().splitlines()


def test_a_sweep_on_the_cluster_gives_the_local_rows_bit_for_bit(cluster, tmp_path):
    """The same four points through Ray and through the local pool: the rows printed and the
    rows in the results file are identical, byte for byte (every metric, every float)."""
    on_ray, ray_lines = _sweep(tmp_path, "ray", "--backend", "ray", "--address", cluster)
    local, local_lines = _sweep(tmp_path, "local", "--workers", "2")
    assert len(on_ray) == 4 and all(r["status"] == "ok" for r in on_ray)
    assert on_ray == local
    assert sorted(ray_lines) == sorted(local_lines)  # the file: in finishing order
    assert {r["stable"] for r in on_ray} == {True, False}  # the grid straddles the limit


KILLER = '''
import signal, os
from pathlib import Path
from ddarm.control.proportional import ProportionalForceController


class Killer(ProportionalForceController):
    """Kills its process at reset: always at k_fp = 2, the first time at k_fp = 1; raises
    at k_fp = 3."""

    law = "killer"

    def reset(self):
        super().reset()
        k = self.gains.k_fp
        if k >= 3.0:
            raise RuntimeError("a bug in this law")
        marker = Path(MARKS) / f"{k}"
        if k >= 2.0 or (k >= 1.0 and not marker.exists()):
            marker.touch()
            os.kill(os.getpid(), signal.SIGKILL)
'''


def test_a_dead_ray_worker_is_retried_once_and_a_raising_law_is_a_failed_row(cluster, tmp_path):
    """A law file (travelling by its spec, its path) that kills its worker once at k_fp = 1,
    every time at k_fp = 2, and raises at k_fp = 3: the first is retried and runs, the second
    is a failed row (worker_died), the third a failed row (raised), the others are kept."""
    marks = tmp_path / "marks"
    marks.mkdir()
    # a worker's environment is the cluster's, not this process's: the folder is in the file
    (tmp_path / "killer.py").write_text(KILLER.replace("MARKS", repr(str(marks))))
    grid = [("controller.gains.k_fp", [0.25, 1.0, 2.0, 3.0])]
    sets = ["duration_s=0.3", f'controller.law="{tmp_path / "killer.py"}:Killer"']
    path = tmp_path / "r.jsonl"
    rows = sweep(SCENARIO, grid, sets, results=path, backend=Backend("ray", cluster))
    by = {r["controller.gains.k_fp"]: r for r in rows}
    assert by[0.25]["status"] == "ok" and by[1.0]["status"] == "ok"  # 1.0: on its retry
    assert by[2.0]["status"] == "failed" and by[2.0]["error_kind"] == "worker_died"
    assert by[3.0]["status"] == "failed" and by[3.0]["error_kind"] == "raised"
    assert "a bug in this law" in by[3.0]["error"]
    assert len(Results(path).read()) == 4


def test_a_resolved_scenario_travels_with_its_law_by_spec(tmp_path):
    """What a worker gets: the resolved scenario pickled, its law by spec. A supervisor's
    phases and a law file arrive in a fresh interpreter (nothing imported there before) with
    the same hash; a law file changed since the sweep began is refused, not run."""
    law = tmp_path / "my_law.py"
    law.write_text(
        "from ddarm.control.integral import IntegralForceController\n"
        "class MyLaw(IntegralForceController):\n    law = 'my_law'\n"
    )
    for rs in (
        load_scenario("full_task"),
        load_scenario("ch6_fig6_2_integral", [f'controller.law="{law}:MyLaw"']),
    ):
        blob = tmp_path / "rs.pickle"
        blob.write_bytes(pickle.dumps(rs))
        code = f"import pickle; print(pickle.loads(open({str(blob)!r}, 'rb').read()).hash())"
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip() == rs.hash()
    ref = pickle.dumps(resolve_law(f"{law}:MyLaw"))
    law.write_text(law.read_text() + "# changed\n")
    with pytest.raises(LawError, match="not the one the sweep was started with"):
        pickle.loads(ref)


def test_a_wrong_address_is_an_error_at_once(tmp_path):
    """Nothing listening, a malformed address, an address without the ray backend, an unknown
    backend: each a one-line error and its exit code, without waiting on Ray's retries."""
    runner = CliRunner()
    base = ["sweep", SCENARIO, "--grid", GRID, *SETS, "--no-figures", "--results",
            str(tmp_path / "r.jsonl")]  # fmt: skip
    cases = [
        (["--backend", "ray", "--address", f"127.0.0.1:{_free_port()}"], 1, "no Ray cluster"),
        (["--backend", "ray", "--address", "head-without-port"], 2, "expected HOST:PORT"),
        (["--address", "127.0.0.1:6379"], 2, "only a ray backend"),
        (["--backend", "dask"], 2, "expected one of local, ray"),
    ]
    for extra, code, words in cases:
        r = runner.invoke(app, [*base, *extra])
        assert r.exit_code == code, (extra, r.output)
        assert words in " ".join(r.output.split()), r.output
    assert not (tmp_path / "r.jsonl").exists()


def _sweep_at(port: int, tmp_path: Path) -> tuple[subprocess.CompletedProcess[str], float]:
    import time

    env = {**os.environ, "DDARM_CLUSTER_CONNECT_S": "3", "RAY_AUTH_TOKEN": "0" * 32}
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-m", "ddarm", "sweep", SCENARIO, "--grid", GRID, *SETS,
         "--no-figures", "--results", str(tmp_path / "r.jsonl"), "--backend", "ray",
         "--address", f"127.0.0.1:{port}"],
        capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    return r, time.monotonic() - t0


def test_a_port_where_no_ray_head_listens_is_named_as_such(tmp_path):
    """An HTTP server where the head should be is said to be no Ray cluster (it does not
    answer HTTP/2's greeting as a Ray head's gRPC port does), not blamed on authentication:
    exit 1 at once, nothing written."""
    import http.server
    import threading

    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args: object) -> None:
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        r, took = _sweep_at(server.server_port, tmp_path)
    finally:
        server.shutdown()
        server.server_close()
    said = " ".join(r.stderr.split())
    assert r.returncode == 1, r.stderr
    assert "something listens there, but it is not a Ray cluster" in said
    assert "token" not in said and "authenticat" not in said
    assert took < 30
    assert not (tmp_path / "r.jsonl").exists() or not (tmp_path / "r.jsonl").read_text()


def test_a_silent_listener_fails_within_the_deadline(tmp_path):
    """A listener that takes the TCP connection and says nothing (Ray would retry it for
    minutes): the sweep fails at the deadline (DDARM_CLUSTER_CONNECT_S) with exit 1 and says
    so, and nothing is written."""
    import socket

    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(16)
        r, took = _sweep_at(listener.getsockname()[1], tmp_path)
    assert r.returncode == 1, r.stderr
    assert "did not take the connection in 3 s" in " ".join(r.stderr.split())
    assert took < 60
    assert not (tmp_path / "r.jsonl").exists() or not (tmp_path / "r.jsonl").read_text()


def test_the_last_cluster_this_machine_started_is_probed_and_named(tmp_path, monkeypatch):
    """Without --address Ray takes RAY_ADDRESS, else the cluster its ray_current_cluster file
    names: a dead one there is refused at once, the file named."""
    from ddarm.batch import cluster
    from ddarm.errors import ClusterError

    (tmp_path / "ray").mkdir()
    (tmp_path / "ray" / "ray_current_cluster").write_text(f"127.0.0.1:{_free_port()}\n")
    monkeypatch.setenv("RAY_TMPDIR", str(tmp_path))
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    with pytest.raises(ClusterError, match="ray_current_cluster"):
        cluster.check(None)
    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{_free_port()}")
    with pytest.raises(ClusterError, match="RAY_ADDRESS"):
        cluster.check(None)


def test_without_ray_the_error_names_the_extra(monkeypatch, tmp_path):
    """Ray not installed: exit 2 and the extra to install, printed as written (not eaten as
    markup)."""
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    r = CliRunner().invoke(
        app, ["sweep", SCENARIO, "--grid", GRID, *SETS, "--no-figures", "--backend", "ray",
              "--results", str(tmp_path / "r.jsonl")],
    )  # fmt: skip
    assert r.exit_code == 2
    assert "pip install 'ddarm[cluster]'" in " ".join(r.output.split())
