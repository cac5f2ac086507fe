"""A run as a rosbag2 (MCAP storage) of standard ROS 2 messages, written with ``rosbags`` (pure
Python; no ROS install needed). Needs the optional extra ``ddarm[ros]``.

One message per topic per tick (:data:`TOPICS`), each stamped at the tick's time: header stamp
and log time are both ``round(t_s × 10⁹)`` ns, so the bag's time starts at the run's t = 0 s
(0 ns, the epoch: a run does not record the wall time it started at). The message types are
those of ROS 2 Jazzy's typestore (the same definitions in Humble and later).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from ddarm.control.controller import Mode
from ddarm.errors import InputError
from ddarm.integrations.run_arm import TOOL_FRAME, WORLD_FRAME, RunArm
from ddarm.results.runlog import RunLog
from ddarm.scenario.schema import direction_vector

#: The ROS 2 distribution whose message definitions the bag carries.
TYPESTORE = Stores.ROS2_JAZZY
#: The rosbag2 metadata version written (9: Jazzy's, with custom data).
BAG_VERSION: Final = 9
#: The message types the bag's messages are made of (each known by its last name here).
_TYPES = (
    "builtin_interfaces/msg/Time", "std_msgs/msg/Header", "std_msgs/msg/String",
    "sensor_msgs/msg/JointState", "geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion",
    "geometry_msgs/msg/Wrench", "geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/Transform",
    "geometry_msgs/msg/TransformStamped", "tf2_msgs/msg/TFMessage",
)  # fmt: skip


@dataclass(frozen=True)
class Topic:
    """A topic of the bag: its name, message type, the frame its header names (``""``: none)
    and what its fields hold (from which arrays of run.npz)."""

    name: str
    msgtype: str
    frame_id: str
    fields: str


TOPICS: tuple[Topic, ...] = (
    Topic("/joint_states", "sensor_msgs/msg/JointState", "",
          "name: the arm's joints (j1 …); position ← q, velocity ← qd, effort ← tau_Nm "
          "(true joint state; the torques sent to the motors)"),
    Topic("/ddarm/force/measured", "geometry_msgs/msg/WrenchStamped", WORLD_FRAME,
          "wrench.force ← force_meas_world_N (tool on environment, what the controller saw); "
          "wrench.torque = 0 (the sensor measures force only)"),
    Topic("/ddarm/force/true", "geometry_msgs/msg/WrenchStamped", WORLD_FRAME,
          "wrench.force ← force_true_world_N (the sensor spring's force, no noise or "
          "sampling); wrench.torque = 0"),
    Topic("/ddarm/force/reference", "geometry_msgs/msg/WrenchStamped", WORLD_FRAME,
          "wrench.force ← force_ref_N × the reference direction (reference.force.direction); "
          "wrench.torque = 0"),
    Topic("/tf", "tf2_msgs/msg/TFMessage", WORLD_FRAME,
          f"one transform {WORLD_FRAME} → {TOOL_FRAME}: translation ← x_tool_world_m (true), "
          "rotation ← the tool frame at q (the arm model's forward kinematics)"),
    Topic("/ddarm/mode", "std_msgs/msg/String", "",
          "data ← the controller mode's name (position, impact, blend, force), every tick"),
)  # fmt: skip


def stamps_ns(t_s: np.ndarray) -> np.ndarray:
    """The ticks' stamps (n,) [ns, int64]: ``round(t_s × 10⁹)``, from the run's t = 0."""
    return np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)


def force_direction_world(log: RunLog) -> tuple[float, float, float]:
    """The reference force's direction (3,) in world: the scenario's
    ``reference.force.direction``, -z where it has no force reference (as the run's references
    take it)."""
    force = (log.scenario.get("reference") or {}).get("force")
    return direction_vector(force.get("direction", "-z") if force else "-z")


def mode_names(mode: np.ndarray, where: str) -> list[str]:
    """Each tick's controller mode by name (``position``, …); :class:`InputError` naming
    ``where`` for a code that is no mode."""
    known = {int(m): m.name.lower() for m in Mode}
    bad = sorted(set(np.unique(mode).tolist()) - set(known))
    if bad:
        raise InputError(
            f"{where}: mode: codes {bad} are no controller mode (expected "
            + ", ".join(f"{k} {v}" for k, v in known.items())
            + ")"
        )
    return [known[int(m)] for m in mode.tolist()]


def write_bag(
    log: RunLog,
    arm: RunArm,
    quaternions_xyzw: np.ndarray,
    bag: Path,
    about: dict[str, str],
    where: str,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, int]:
    """Write ``log`` as a rosbag2 folder ``bag`` (which must not exist): :data:`TOPICS`, one
    message each per tick, ``quaternions_xyzw`` (n, 4) the tool's orientation, ``about`` the
    bag's custom data; return each topic's message count. ``progress(k, n)`` is called now and
    then."""
    a = log.arrays
    n = len(a["t_s"])
    store = get_typestore(TYPESTORE)
    T: dict[str, Any] = {name.rpartition("/")[2]: store.types[name] for name in _TYPES}
    Header, Time, Vector3 = T["Header"], T["Time"], T["Vector3"]

    stamps = stamps_ns(a["t_s"]).tolist()
    names = list(arm.joint_names)
    q, qd, tau = (np.ascontiguousarray(a[k], dtype=np.float64) for k in ("q", "qd", "tau_Nm"))
    direction = np.asarray(force_direction_world(log))
    forces = {
        "/ddarm/force/measured": a["force_meas_world_N"].tolist(),
        "/ddarm/force/true": a["force_true_world_N"].tolist(),
        "/ddarm/force/reference": (a["force_ref_N"][:, None] * direction).tolist(),
    }
    x_tool = a["x_tool_world_m"].tolist()
    quats = quaternions_xyzw.tolist()
    modes = mode_names(a["mode"], where)
    zero = Vector3(x=0.0, y=0.0, z=0.0)

    def wrench(header: Any, f: list[float]) -> Any:
        force = Vector3(x=f[0], y=f[1], z=f[2])
        return T["WrenchStamped"](header=header, wrench=T["Wrench"](force=force, torque=zero))

    def tf(header: Any, x: list[float], r: list[float]) -> Any:
        pose = T["Transform"](translation=Vector3(x=x[0], y=x[1], z=x[2]),
                              rotation=T["Quaternion"](x=r[0], y=r[1], z=r[2], w=r[3]))  # fmt: skip
        one = T["TransformStamped"](header=header, child_frame_id=TOOL_FRAME, transform=pose)
        return T["TFMessage"](transforms=[one])

    writer = Writer(bag, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    for key, value in about.items():
        writer.set_custom_data(key, value)
    writer.open()
    try:
        conns = {t.name: writer.add_connection(t.name, t.msgtype, typestore=store) for t in TOPICS}
        for k, ns in enumerate(stamps):
            stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
            bare = Header(stamp=stamp, frame_id="")
            world = Header(stamp=stamp, frame_id=WORLD_FRAME)
            msgs = {
                "/joint_states": T["JointState"](header=bare, name=names, position=q[k],
                                                 velocity=qd[k], effort=tau[k]),
                **{topic: wrench(world, f[k]) for topic, f in forces.items()},
                "/tf": tf(world, x_tool[k], quats[k]),
                "/ddarm/mode": T["String"](data=modes[k]),
            }  # fmt: skip
            for topic, msg in msgs.items():
                writer.write(conns[topic], ns, store.serialize_cdr(msg, msg.__msgtype__))
            if progress is not None and k % 1000 == 0:
                progress(k, n)
    except BaseException:
        writer.abort()
        raise
    writer.close()
    return {t.name: writer.counts[conns[t.name].id] for t in TOPICS}
