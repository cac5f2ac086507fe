"""The rerun recording of a run: what it holds, that it reads back, and that a failed run's
recording holds every tick up to the failure."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ddarm.potentials.spec import ObstacleSpec, build_obstacle
from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.viz.recording import isosurface_meshes, write_recording

RERUN = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")


def _rows(rrd: Path) -> dict[str, int]:
    """Rows per entity of a recording (its static series styles left out), read back by the
    rerun CLI (`rerun rrd print`)."""
    out = subprocess.run(
        [RERUN, "rrd", "print", str(rrd)], capture_output=True, text=True, check=True
    ).stdout
    rows: dict[str, int] = {}
    pattern = r"^Chunk\(\S+\) with (\d+) rows \([^)]*\) - (\S+) - data columns: \[(.*)\]"
    for n, entity, columns in re.findall(pattern, out, re.M):
        if not columns.startswith("SeriesLines"):
            rows[entity] = rows.get(entity, 0) + int(n)
    return rows


def _verify(rrd: Path) -> None:
    subprocess.run([RERUN, "rrd", "verify", str(rrd)], capture_output=True, check=True)


def test_recording_holds_the_timeline_the_arm_and_the_obstacles(tmp_path: Path):
    """Forces, tool motion, torques and mode on sim_time, one row per tick; body poses; the
    commanded-force arrow; the obstacle's isopotential surfaces; events."""
    sim = loop.build(load_scenario("full_task", ["duration_s=6.0"]))
    log = loop.run(sim)
    rrd = write_recording(log, sim, tmp_path / "run.rrd")
    _verify(rrd)
    rows = _rows(rrd)
    n = len(log.arrays["t_s"])
    for entity in ("/force/meas", "/force/ref", "/force/true", "/tool/position/z", "/mode"):
        assert rows[entity] == n, entity
    assert rows["/torque/j3"] == n and rows["/tool/velocity/x"] == n
    assert rows["/world/bodies/link1"] >= 6.0 * 60 and "/world/force_cmd" in rows
    assert any(e.startswith("/world/obstacles/0_box/K0") for e in rows)
    assert rows["/events"] >= 3  # contact made, the impact peak, the mode switches
    assert "/controller" in rows  # the law and gains in effect
    assert "/world/bodies/env_surface" in rows  # the environment surface moves too
    assert "/__properties/summary" in rows  # scenario, seed, versions, hash


def test_isosurface_of_level_zero_is_the_box():
    """The K = 0 mesh of a box lies on the box: max |p_i| / h_i = 1 to the ray sampling."""
    spec = ObstacleSpec(
        shape="box", centre=(0.5, 0.1, 0.3), dimensions={"width": 0.1, "height": 0.06, "depth": 0.2}
    )
    ob = build_obstacle(spec)
    (v, tri), (v1, _) = isosurface_meshes(ob, (0.0, 0.5))
    ratio = np.max(np.abs(v - np.array(spec.centre)) / np.array([0.05, 0.03, 0.1]), axis=1)
    step = 2.5 * 1.5 * 0.1 / 47  # the ray's sample spacing
    assert np.all(np.abs(ratio - 1.0) < step / 0.03)
    assert tri.max() < len(v)
    # the K = 0.5 surface encloses the box
    assert np.all(
        np.linalg.norm(v1 - spec.centre, axis=1) > np.linalg.norm(v - spec.centre, axis=1)
    )


def test_unstable_run_leaves_a_readable_recording_up_to_the_failure(tmp_path: Path):
    """RK4 at this step diverges: exit 1, the partial log, and a recording that reads back
    with every logged tick and the failure as an ERROR event."""
    rrd = tmp_path / "failed.rrd"
    r = subprocess.run(
        [
            *(sys.executable, "-m", "ddarm", "run", "press_soft"),
            *("--set", 'plant.integrator="RK4"', "--out", str(tmp_path)),
            *("--rrd", str(rrd), "--json"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert r.returncode == 1, r.stderr
    assert json.loads(r.stdout)["status"] == "failed"
    _verify(rrd)
    with np.load(tmp_path / "run.npz") as z:
        n = len(z["t_s"])
    assert 0 < n < 900 and _rows(rrd)["/force/meas"] == n
    out = subprocess.run(
        [RERUN, "rrd", "print", "-vvv", str(rrd)], capture_output=True, text=True, check=True
    ).stdout
    assert "run failed" in out and "ERROR" in out


@pytest.mark.parametrize("missing", ["nothing.rrd"])
def test_view_of_a_missing_file_exits_2(tmp_path: Path, missing: str):
    r = subprocess.run(
        [sys.executable, "-m", "ddarm", "view", str(tmp_path / missing), "--web"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert r.returncode == 2 and "no such recording" in r.stderr


def test_run_view_without_display_serves_the_web_viewer(tmp_path: Path):
    """`ddarm run --view` with no display writes the recording, serves the web viewer and
    prints its address; stopping ddarm stops the viewer."""
    import contextlib
    import os
    import signal
    import time

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.Popen(
        [
            *(sys.executable, "-m", "ddarm", "run", "press_soft", "--set", "duration_s=0.3"),
            *("--out", str(tmp_path), "--view", "--no-plots"),
        ],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        env=env,
        start_new_session=True,
    )
    seen = ""
    try:
        t0 = time.monotonic()
        assert proc.stderr is not None
        while time.monotonic() - t0 < 120 and "web viewer: http://" not in seen:
            line = proc.stderr.readline()
            if not line:
                break
            seen += line
    finally:
        proc.terminate()
        proc.wait(timeout=20)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        if proc.stderr is not None:
            proc.stderr.close()
    assert "web viewer: http://127.0.0.1:9090/?url=" in seen, seen
    assert (tmp_path / "recording.rrd").is_file()


def _ray_hits_box(eye: np.ndarray, p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the segment eye → p passes through the box [lo, hi] (slab method)."""
    d = p - eye
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - eye) / d, (hi - eye) / d
    t_in = np.nanmax(np.minimum(t1, t2))
    t_out = np.nanmin(np.maximum(t1, t2))
    return bool(t_in <= t_out and t_out >= 0.0 and t_in <= 1.0)


def test_the_3d_view_frames_the_path_round_the_obstacle():
    """The default camera of full_task's recording sees the whole tool path and the box
    within 25° of its axis, and no line of sight from it to the tool, where the tool passes
    within 10 cm of the box, goes through the box: the tool is seen going round it, not
    inside it."""
    from ddarm.reproduce.claims import run_cached
    from ddarm.viz.recording import framing

    log = run_cached("full_task")
    eye, target = (np.array(v) for v in framing(log))
    axis = (target - eye) / np.linalg.norm(target - eye)
    x = log.arrays["x_tool_world_m"]
    c, half = np.array([0.52, 0.12, 0.36]), np.array([0.03, 0.03, 0.15])
    corners = c + half * np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)])
    for p in np.vstack([x, corners]):
        u = (p - eye) / np.linalg.norm(p - eye)
        assert np.degrees(np.arccos(np.clip(u @ axis, -1, 1))) < 25.0
    near = np.abs(x[:, :2] - c[:2]).max(axis=1) < 0.1
    assert near.any()
    assert not any(_ray_hits_box(eye, p, c - half, c + half) for p in x[near])


def test_a_moving_obstacle_moves_in_the_recording_and_the_arrow_scales(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
):
    """full_task_moving: the post's entity is placed over time (its meshes and isopotentials
    drawn in its frame move with it), the fixed box once; the commanded-force arrows are the
    force times the scale asked for; a scale that is not a positive length is refused."""
    import rerun as rr

    from ddarm.errors import InputError

    sim = loop.build(load_scenario("full_task_moving", ["duration_s=5.5"]))
    log = loop.run(sim)
    seen = []
    columns = rr.Arrows3D.columns

    def spy(**kw):  # type: ignore[no-untyped-def]
        seen.append(np.asarray(kw["vectors"]))
        return columns(**kw)

    monkeypatch.setattr(rr.Arrows3D, "columns", spy)
    rrd = write_recording(log, sim, tmp_path / "moving.rrd", force_arrow_m_per_N=0.02)
    _verify(rrd)
    rows = _rows(rrd)
    assert rows["/world/obstacles/1_box"] >= 5.5 * 60  # placed at the pose rate
    assert rows["/world/obstacles/0_box"] == 1  # fixed: placed once
    assert any(e.startswith("/world/obstacles/1_box/K1") for e in rows)
    from ddarm.viz.recording import _pose_ticks

    f = log.arrays["force_cmd_world_N"][_pose_ticks(log)]
    np.testing.assert_allclose(np.vstack(seen), 0.02 * f, rtol=1e-12)
    with pytest.raises(InputError, match="m/N"):
        write_recording(log, sim, tmp_path / "bad.rrd", force_arrow_m_per_N=0.0)
    r = subprocess.run(
        [sys.executable, "-m", "ddarm", "run", "press_soft", "--set", "duration_s=0.1",
         "--out", str(tmp_path / "o"), "--force-arrow", "-1"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert r.returncode == 2 and "--force-arrow" in r.stderr


def _listening(port: int) -> list[str]:
    """The local addresses (hex, as /proc/net/tcp* has them) listening on ``port``."""
    out = []
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(name) as f:
            for line in f.read().splitlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                addr, p = local.rsplit(":", 1)
                if int(p, 16) == port and state == "0A":  # 0A: LISTEN
                    out.append(addr)
    return out


def test_the_web_viewer_listens_on_this_machine_only(tmp_path: Path):
    """`ddarm view --web` serves the recording and its data on 127.0.0.1 alone (it listened
    on every interface): both ports bound to the loopback address, and the printed address
    says so."""
    import contextlib
    import os
    import signal
    import socket
    import time

    sim = loop.build(load_scenario("press_soft", ["duration_s=0.2"]))
    rrd = write_recording(loop.run(sim), sim, tmp_path / "p.rrd")
    with socket.socket() as s:  # a free pair of ports, as the browser test finds them
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    port = port if port < 65000 else 9500
    proc = subprocess.Popen(
        [sys.executable, "-m", "ddarm", "view", str(rrd), "--web", "--port", str(port)],
        stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, start_new_session=True,
    )  # fmt: skip
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 60 and not (_listening(port) and _listening(port + 1)):
            time.sleep(0.2)
        assert _listening(port) == ["0100007F"] and _listening(port + 1) == ["0100007F"]
        time.sleep(2.0)  # ddarm prints the address once the viewer has stayed up 1 s
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=20)
        assert proc.stderr is not None
        text = proc.stderr.read()
        proc.stderr.close()
    assert f"web viewer: http://127.0.0.1:{port}/?url=" in text


def test_the_viewer_refuses_what_it_cannot_serve(tmp_path: Path):
    """Exit 2 with a message, and no viewer started, for: a file that is not a recording, a
    port whose data port would be 65536, a port already taken, an address that is not one;
    and `ddarm run --view` with a bad --port before it runs."""
    import socket

    sim = loop.build(load_scenario("press_soft", ["duration_s=0.2"]))
    rrd = write_recording(loop.run(sim), sim, tmp_path / "p.rrd")
    (tmp_path / "not.rrd").write_text("not a recording")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        taken = busy.getsockname()[1]
        for args, expected in (
            ([str(tmp_path / "not.rrd")], "not a rerun recording"),
            ([str(rrd), "--port", "65535"], "must be in [1, 65534]"),
            ([str(rrd), "--port", str(taken)], f"port {taken} on 127.0.0.1 is taken"),
            ([str(rrd), "--bind", "here"], "not an IP address"),
        ):
            r = subprocess.run(
                [sys.executable, "-m", "ddarm", "view", *args, "--web"],
                capture_output=True, text=True, timeout=60, check=False,
            )  # fmt: skip
            assert r.returncode == 2 and expected in r.stderr, (args, r.stderr)
    r = subprocess.run(
        [sys.executable, "-m", "ddarm", "run", "press_soft", "--view", "--port", "70000",
         "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert r.returncode == 2 and "--port 70000" in r.stderr
    assert not (tmp_path / "o").exists()  # refused before it ran


def test_each_switch_is_one_event_row_in_words():
    """The flagship's switches, each once, as "position → impact (measured force … N)": the
    supervisor's record in words, no second row for the same switch, no raw JSON."""
    from ddarm.viz.recording import _mode_events

    log = loop.run(loop.build(load_scenario("full_task", ["duration_s=6.0"])))
    rows = _mode_events(log)
    texts = [text for _, _, text in rows]
    assert len(rows) == len(log.switches) >= 3
    assert texts[0].startswith("position → impact (measured force ")
    assert all("→" in t and "None" not in t and "{" not in t for t in texts)
    assert [t for t, _, _ in rows] == [s["t_s"] for s in log.switches]


def test_a_laws_telemetry_is_in_the_recording(tmp_path: Path):
    """adaptive_integral's estimate and gain (its telemetry) are series of their own under
    /law, one row per tick, and the blueprint gives each a tab."""
    from ddarm.viz.recording import blueprint

    sim = loop.build(load_scenario("ch8_adaptive_stiffening", ["duration_s=1.0"]))
    log = loop.run(sim)
    rrd = write_recording(log, sim, tmp_path / "run.rrd")
    _verify(rrd)
    rows = _rows(rrd)
    n = len(log.arrays["t_s"])
    assert rows["/law/stiffness_estimate_N_per_m"] == n and rows["/law/k_fi_per_s"] == n
    right = blueprint(law_signals=("k_fi_per_s",)).root_container.contents[1]
    tabs = right.contents[2]  # under the force and the tool's motion: torques, then the law's
    assert [v.origin for v in tabs.contents] == ["/torque", "/law/k_fi_per_s"]
    assert blueprint().root_container.contents[1].contents[2].origin == "/torque"
