"""``ddarm export`` (issue 28, part 4): a run as a rosbag2 of standard ROS 2 messages, read back
with rosbags' own reader, and as CSV and Parquet tables, each compared with run.npz read
independently; the export folder is the export's alone, written whole or not at all."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from typer.testing import CliRunner

from ddarm.cli.app import app
from ddarm.integrations.run_arm import tool_quaternions_xyzw
from ddarm.plant.compose import ArmLayout
from ddarm.run import loop
from ddarm.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
#: The DD Arm II's joints, as its model names them; its third is a slide.
JOINTS = ["j1", "j2", "j3", "j4", "j5", "j6"]
MODES = {0: "position", 1: "impact", 2: "blend", 3: "force"}
TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/ddarm/force/measured": "geometry_msgs/msg/WrenchStamped",
    "/ddarm/force/true": "geometry_msgs/msg/WrenchStamped",
    "/ddarm/force/reference": "geometry_msgs/msg/WrenchStamped",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/ddarm/mode": "std_msgs/msg/String",
}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A saved run through all four modes: Fig. 6.13's approach, impact, blend and integral
    control (0.6 s, 180 ticks)."""
    folder = tmp_path_factory.mktemp("export") / "run"
    log = loop.run(loop.build(load_scenario("ch6_fig6_13_impact_transition", ["duration_s=0.6"])))
    log.save(folder)
    return folder


@pytest.fixture(scope="module")
def npz(run_dir: Path) -> dict[str, np.ndarray]:
    """The run's arrays, read with numpy alone."""
    with np.load(run_dir / "run.npz") as z:
        return {k: z[k] for k in z.files}


def _export(*args: str) -> tuple[int, str, str]:
    r = CliRunner().invoke(app, ["export", *args])
    return r.exit_code, r.stdout, r.stderr


def _stamps(t_s: np.ndarray) -> list[int]:
    return [round(float(t) * 1e9) for t in t_s]


def _rotation(x: float, y: float, z: float, w: float) -> np.ndarray:
    """The rotation matrix of a unit quaternion (x, y, z, w)."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def _mujoco_tool_frames(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """MuJoCo's tool body frame (n, 3, 3) at the arm joints and sensor slides of ``qpos``
    (``model``: the arm without an environment)."""
    lay = ArmLayout.of(model)
    data = mujoco.MjData(model)
    n_arm = lay.arm_qpos.stop
    out = []
    for row in qpos:
        data.qpos[:] = 0.0
        data.qpos[: n_arm + 3] = row[: n_arm + 3]  # j1..jN, then the sensor's three slides
        mujoco.mj_kinematics(model, data)
        out.append(data.xmat[lay.tool_body].reshape(3, 3).copy())
    return np.array(out)


def test_the_tool_orientation_is_mujocos_at_any_joints(arm_only_model, arm_model, rng):
    """The TF's quaternions (x, y, z, w) are MuJoCo's tool frame at joint angles across the
    arm's range, far from the identity, and continuous from one row to the next."""
    lay = ArmLayout.of(arm_only_model)
    q = rng.uniform(-2.5, 2.5, (200, 6))
    q[:, 2] = rng.uniform(-0.1, 0.0, 200)  # the slide j3 [m]
    q = np.cumsum(q * 0.05, axis=0)  # a path, so that continuity means something
    q[:, 2] = np.clip(q[:, 2], -0.1, 0.0)
    quats = tool_quaternions_xyzw(arm_model, q)
    qpos = np.zeros((len(q), arm_only_model.nq))
    qpos[:, lay.arm_qpos] = q
    frames = _mujoco_tool_frames(arm_only_model, qpos)
    assert np.abs(np.array([_rotation(*r) for r in quats]) - frames).max() < 1e-12
    assert np.abs(frames - np.eye(3)).max() > 1.0  # the check can tell one rotation from another
    assert np.all(np.einsum("ij,ij->i", quats[1:], quats[:-1]) > 0)


def test_the_bag_read_back_is_the_run(run_dir, npz, tmp_path, arm_only_model):
    """The bag, read with rosbags' Reader and its typestore, holds one message per topic per
    tick, stamped (log time and header) at round(t_s × 1e9) ns; joint states, forces and the
    tool's position are run.npz's float64 bits; the TF's rotation is MuJoCo's tool frame at the
    logged state; modes by name."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    code, out, err = _export(str(run_dir), "--format", "rosbag2", "--out", str(tmp_path / "b"),
                             "--json")  # fmt: skip
    assert code == 0, err
    said = json.loads(out)
    n = len(npz["t_s"])
    assert said["ticks"] == n and said["messages"] == 6 * n
    assert {t["topic"]: t["messages"] for t in said["topics"]} == dict.fromkeys(TOPICS, n)
    store = get_typestore(Stores.ROS2_JAZZY)
    got: dict[str, list] = {t: [] for t in TOPICS}
    with Reader(tmp_path / "b") as bag:
        assert {c.topic: c.msgtype for c in bag.connections} == TOPICS
        assert bag.message_count == 6 * n and bag.start_time == 0
        for conn, t_ns, raw in bag.messages():
            got[conn.topic].append((t_ns, store.deserialize_cdr(raw, conn.msgtype)))
    stamps = _stamps(npz["t_s"])
    for topic, msgs in got.items():
        assert [t for t, _ in msgs] == stamps, topic
        if topic != "/ddarm/mode":
            headers = [m.transforms[0].header if topic == "/tf" else m.header for _, m in msgs]
            assert [h.stamp.sec * 10**9 + h.stamp.nanosec for h in headers] == stamps, topic
            frame = "" if topic == "/joint_states" else "world"
            assert {h.frame_id for h in headers} == {frame}, topic
    joints = [m for _, m in got["/joint_states"]]
    assert all(m.name == JOINTS for m in joints)
    for field, array in (("position", "q"), ("velocity", "qd"), ("effort", "tau_Nm")):
        assert np.array_equal(np.array([getattr(m, field) for m in joints]), npz[array]), field
    direction = np.array([0.0, 0.0, -1.0])  # the scenario's reference.force.direction, -z
    for topic, expected in (("measured", npz["force_meas_world_N"]),
                            ("true", npz["force_true_world_N"]),
                            ("reference", npz["force_ref_N"][:, None] * direction)):  # fmt: skip
        w = [m.wrench for _, m in got[f"/ddarm/force/{topic}"]]
        assert np.array_equal(np.array([[v.force.x, v.force.y, v.force.z] for v in w]), expected)
        assert all(v.torque.x == v.torque.y == v.torque.z == 0.0 for v in w)
    tfs = [m.transforms for _, m in got["/tf"]]
    assert all(len(t) == 1 and t[0].child_frame_id == "tool_tip" for t in tfs)
    tr = [t[0].transform for t in tfs]
    xyz = np.array([[v.translation.x, v.translation.y, v.translation.z] for v in tr])
    assert np.array_equal(xyz, npz["x_tool_world_m"])
    quats = np.array([[v.rotation.x, v.rotation.y, v.rotation.z, v.rotation.w] for v in tr])
    assert np.allclose(np.linalg.norm(quats, axis=1), 1.0, rtol=0, atol=1e-12)
    R = [_rotation(*r) for r in quats]
    assert np.abs(np.array(R) - _mujoco_tool_frames(arm_only_model, npz["qpos"])).max() < 1e-12
    modes = [m.data for _, m in got["/ddarm/mode"]]
    assert modes == [MODES[int(c)] for c in npz["mode"]] and set(modes) == set(MODES.values())


def _expected_columns(npz: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each column the table should hold, by name, from run.npz: the DD Arm II's joint units
    named per joint, vectors by index, MuJoCo's state without a unit."""
    units = {"q": ["rad"] * 2 + ["m"] + ["rad"] * 3, "qd": ["rad_s"] * 2 + ["m_s"] + ["rad_s"] * 3}
    units |= {"q_meas": units["q"], "qd_meas": units["qd"]}
    out: dict[str, np.ndarray] = {}
    for k, a in npz.items():
        for i in range(a.shape[1]) if a.ndim == 2 else [None]:
            if i is None:
                name = k
            elif k in units:
                name = f"{k}_{units[k][i]}[{i}]"
            elif k == "tau_Nm":
                name = f"tau_{'N' if i == 2 else 'Nm'}[{i}]"
            else:
                name = f"{k}[{i}]"
            out[name] = a if i is None else a[:, i]
    return out


def test_the_csv_is_the_run(run_dir, npz, tmp_path):
    """The CSV has one column per component of each array of run.npz, named with its unit
    and index (q_rad[0], q_m[2], tau_N[2], force_meas_world_N[2]), and one row per tick
    whose numbers read back to run.npz's float64 bits (booleans as 0 and 1)."""
    code, _, err = _export(str(run_dir / "run.npz"), "--format", "csv", "--out",
                           str(tmp_path / "t"))  # fmt: skip
    assert code == 0, err
    path = tmp_path / "t" / "run.csv"
    with open(path, newline="", encoding="utf-8") as fh:
        header = next(csv.reader(fh))
    values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    expected = _expected_columns(npz)
    assert sorted(header) == sorted(expected) and len(header) == len(set(header))
    assert header[:4] == ["t_s", "q_rad[0]", "q_rad[1]", "q_m[2]"]
    assert values.shape == (len(npz["t_s"]), len(expected))
    for j, name in enumerate(header):
        assert np.array_equal(values[:, j], expected[name].astype(np.float64)), name


def test_the_parquet_is_the_run(run_dir, npz, tmp_path):
    """The Parquet table has the CSV's columns with run.npz's types and values, each field
    with its unit, and the stamps' epoch in the file's metadata."""
    import pyarrow.parquet as pq

    code, _, err = _export(str(run_dir), "--format", "parquet", "--out", str(tmp_path / "p"))
    assert code == 0, err
    table = pq.read_table(tmp_path / "p" / "run.parquet")
    expected = _expected_columns(npz)
    assert sorted(table.column_names) == sorted(expected)
    for name, want in expected.items():
        got = table.column(name).to_numpy()
        assert got.dtype == want.dtype and np.array_equal(got, want), name
    meta = table.schema.field("q_m[2]").metadata
    assert meta[b"unit"] == b"m" and meta[b"array"] == b"q" and meta[b"index"] == b"2"
    assert b"t = 0 s is 0 ns" in table.schema.metadata[b"ddarm.stamps"]


def test_an_export_never_replaces_what_it_did_not_write(run_dir, tmp_path):
    """A folder of someone's files is refused (exit 2, named; with --force the export goes
    beside them); a run folder is refused, --force or not; an earlier export is replaced,
    a file put beside it kept."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine\n")
    code, _, err = _export(str(run_dir), "--format", "csv", "--out", str(mine))
    assert code == 2 and str(mine) in " ".join(err.split()) and "notes.txt" in err
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    before = {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()}
    for extra in ([], ["--force"]):
        code, _, err = _export(str(run_dir), "--format", "rosbag2", "--out", str(run_dir), *extra)
        assert code == 2 and "another ddarm command" in err
    assert {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()} == before
    code, _, err = _export(str(run_dir), "--format", "csv", "--out", str(mine), "--force")
    assert code == 0, err
    assert (mine / "notes.txt").read_text() == "mine\n" and (mine / "run.csv").is_file()
    bag = tmp_path / "bag"
    assert _export(str(run_dir), "--format", "rosbag2", "--out", str(bag))[0] == 0
    (bag / "README").write_text("about this bag\n")
    assert _export(str(run_dir), "--format", "csv", "--out", str(bag))[0] == 0
    assert sorted(p.name for p in bag.iterdir() if not p.name.startswith(".")) == [
        "README", "export.json", "run.csv"]  # fmt: skip


def test_a_bad_run_is_refused_without_a_traceback(run_dir, tmp_path):
    """A missing run, a file that is not run.npz, a folder that is no run, a cut run.npz and
    a wrong format exit 2 with one line naming what is wrong, and write nothing."""
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "summary.json").write_bytes((run_dir / "summary.json").read_bytes())
    (cut / "run.npz").write_bytes((run_dir / "run.npz").read_bytes()[:3000])
    (tmp_path / "empty").mkdir()
    cases = [
        (tmp_path / "nothere", "csv", "no such run folder"),
        (run_dir / "summary.json", "csv", "expected a run folder or its run.npz"),
        (tmp_path / "empty", "rosbag2", "not a saved run"),
        (cut, "rosbag2", "run.npz: not a whole run's arrays"),
        (run_dir, "bag", "unknown export format 'bag' (did you mean 'rosbag2'?)"),
    ]
    for run, fmt, message in cases:
        code, out, err = _export(str(run), "--format", fmt, "--out", str(tmp_path / "o"))
        said = " ".join(err.split())
        assert code == 2 and message in said and "Traceback" not in said, (run, said)
        assert out == "" and not (tmp_path / "o").exists()


def test_without_the_ros_extra_the_bag_names_it(run_dir, tmp_path, monkeypatch):
    """Without rosbags installed, --format rosbag2 exits 2 naming pip install 'ddarm[ros]',
    and writes nothing."""
    monkeypatch.setitem(sys.modules, "rosbags", None)  # as if not installed
    code, _, err = _export(str(run_dir), "--format", "rosbag2", "--out", str(tmp_path / "b"))
    assert code == 2 and "pip install 'ddarm[ros]'" in err and not (tmp_path / "b").exists()


_KILLED = """
import os, signal, sys
from ddarm.integrations import export, rosbag2

def killed(k, n):
    os.kill(os.getpid(), signal.SIGKILL)  # the first progress call: the bag is half written

real = rosbag2.write_bag
rosbag2.write_bag = lambda *a: real(*a[:-1], killed)
export.export_run(sys.argv[1], "rosbag2", sys.argv[2])
"""


def test_a_killed_export_leaves_the_earlier_bag_whole(run_dir, tmp_path):
    """An export killed (SIGKILL) while it writes the bag leaves the earlier export in DIR as
    it was, and its staging folder beside DIR, which the next export removes."""
    from rosbags.rosbag2 import Reader

    bag = tmp_path / "bag"
    assert _export(str(run_dir), "--format", "rosbag2", "--out", str(bag))[0] == 0
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    r = subprocess.run([sys.executable, "-c", _KILLED, str(run_dir), str(bag)], env=env,
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == -signal.SIGKILL, r.stderr
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before
    left = [p.name for p in tmp_path.iterdir() if p.name.startswith(".bag.partial-")]
    assert len(left) == 1
    with Reader(bag) as whole:
        assert whole.message_count == 6 * 180
    assert _export(str(run_dir), "--format", "rosbag2", "--out", str(bag))[0] == 0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".bag.partial-")]


def test_the_export_guide_names_every_topic_and_its_type():
    """docs/guide/export.md's topics table has a row for each topic the bag holds, with its
    message type and frame."""
    from ddarm.integrations.rosbag2 import TOPICS as WRITTEN

    page = (ROOT / "docs" / "guide" / "export.md").read_text(encoding="utf-8")
    rows = {line.split("|")[1].strip(" `"): line for line in page.splitlines()
            if line.startswith("| `/")}  # fmt: skip
    assert set(rows) == {t.name for t in WRITTEN}
    for t in WRITTEN:
        assert f"`{t.msgtype}`" in rows[t.name] and (t.frame_id or "-") in rows[t.name], t.name
