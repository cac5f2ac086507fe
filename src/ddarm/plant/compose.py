"""Compose the MuJoCo model of a run: the arm, its force sensor, one environment, and the
plant's imperfections.

The arm comes from ``models/<name>.xml``. The force sensor and the tool
(``models/sensors/force_sensor.xml``: the compliant joint's three slides) are attached at the
arm's ``flange`` site, for the DD Arm II as for any arm (an arm file that carries its own
sensor slides keeps them). An environment from ``models/environments/<env>.xml`` (all found
on the search path, :mod:`ddarm.core.paths`) is attached as a second body tree. The controller's
Pinocchio model is built from the same composed arm (:func:`composed_arm_file`), without the
environment.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from ddarm.core import paths
from ddarm.errors import InputError, ModelFileError, UnknownNameError
from ddarm.plant import contact, fixtures
from ddarm.plant import environments as envs

#: The arm's site the force sensor is composed onto, and the sensor's file (on the search path).
FLANGE_SITE = "flange"
FORCE_SENSOR = "force_sensor"
SENSOR_JOINTS = ("sensor_x", "sensor_y", "sensor_z")  # the force sensor's slides (tool x, y, z)
TOOL_BODY = "tool"
TOOL_SITE = "tool_tip"
TOOL_TIP_GEOM = "tool_tip"  # the one geom of the tool that collides
ENV_PREFIX = "env_"
#: The arm file's custom numeric that says how many of its leading joints the Cartesian force
#: drives (through J_vᵀ); the laws hold the rest in joint space (the DD Arm II: 3, its wrist
#: held). Without it, the force drives every joint, and the loop holds the tool's orientation
#: and the arm's posture (:mod:`ddarm.control.posture`).
FORCE_JOINTS_NUMERIC = "ddarm_force_joints"
#: The arm file's custom numeric holding its start posture (one angle per joint), for an arm
#: whose force drives every joint: the scenario's ``start.posture_rad`` when it sets none.
POSTURE_NUMERIC = "ddarm_posture"


def available_models() -> list[str]:
    """Names of the arm models on the search path (``models/*.xml``)."""
    return list(paths.available("model"))


def model_path(name_or_path: str) -> Path:
    """The MJCF file of arm model ``name_or_path`` (a name on the search path, or a file)."""
    return paths.find("model", name_or_path)


@dataclass(frozen=True)
class EnvironmentSpec:
    """Which environment to attach and the overrides of its spring-damper mount.

    ``None`` keeps the value of the environment's MJCF file.
    """

    name: str = "soft"
    stiffness_N_per_m: float | None = None
    damping_Ns_per_m: float | None = None
    mass_kg: float | None = None
    #: a contact-rendered surface's (None: the file's): Coulomb μ, its tilt about the world
    #: y axis [deg], the radius of its cylinder [m], the pairs' condim (3, or 6 with
    #: torsional and rolling friction)
    friction: float | None = None
    tilt_deg: float = 0.0
    radius_m: float | None = None
    condim: int = 3
    #: a hole fixture's (:mod:`ddarm.plant.fixtures`; None: the file's): the diametral
    #: clearance over the tool's diameter, the chamfer's radial width and its angle from the
    #: hole's axis, the hole's depth
    clearance_m: float | None = None
    chamfer_width_m: float | None = None
    chamfer_angle_deg: float | None = None
    hole_depth_m: float | None = None


#: The tool of the force sensor's own file: a 10 mm sphere at the end of a shaft.
SPHERE_TIP = "sphere_tip"


@dataclass(frozen=True)
class ToolSpec:
    """The tool on the force sensor: :data:`SPHERE_TIP` (the sensor file's own), or a tool
    file's name on the search path (``models/tools/<name>.xml``: ``peg``) or its path, with the
    overrides of its cylinder's diameter and length [m] (None: the file's)."""

    name: str = SPHERE_TIP
    diameter_m: float | None = None
    length_m: float | None = None


@dataclass(frozen=True)
class ArmLayout:
    """Indices into a compiled model, resolved once so the loop never looks names up."""

    arm_qpos: slice  # qpos of j1..jN (contiguous, so indexing makes a view)
    arm_dof: slice  # dofs of j1..jN
    sensor_qpos: slice  # qpos of the sensor slides (tool frame x, y, z)
    sensor_dof: slice
    sensor_stiffness_N_per_m: float
    tool_body: int
    tool_site: int
    tool_mass_kg: float  # mass beyond the sensor spring
    env_body: int  # -1 without an environment
    env_qpos: int  # -1 without an environment
    env_dof: int
    env_axis_world: np.ndarray  # (3,) direction of the environment's slide joint
    dof_names: tuple[str, ...]
    #: the leading arm joints the Cartesian force drives (:data:`FORCE_JOINTS_NUMERIC`)
    force_joints: int = 0
    #: the contact pairs of a contact-rendered surface with the tool tip (empty otherwise)
    env_pairs: tuple[int, ...] = ()

    @property
    def contact_rendered(self) -> bool:
        """Whether the environment is fixed geometry MuJoCo's contact renders."""
        return bool(self.env_pairs)

    @property
    def n_arm(self) -> int:
        """The number of arm joints (6 on the DD Arm II)."""
        return self.arm_dof.stop - self.arm_dof.start

    @property
    def held_joints(self) -> int:
        """The arm joints the laws hold in joint space (the DD Arm II's wrist: 3; 0 on an arm
        whose every joint the Cartesian force drives)."""
        return self.n_arm - self.force_joints

    @staticmethod
    def of(model: mujoco.MjModel) -> ArmLayout:
        """Resolve the layout of ``model``."""

        def jid(name: str) -> int:
            return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name))

        where = model.names.decode(errors="ignore").split("\x00")[0] or "model"
        joints = arm_joints(model)
        arm = [jid(n) for n in joints]
        sensor = [jid(n) for n in SENSOR_JOINTS]
        if not arm or min(sensor) < 0:
            raise ModelFileError(where, f"expected joints j1, j2, … and {', '.join(SENSOR_JOINTS)}")
        driven = [int(model.actuator_trnid[i, 0]) for i in range(model.nu)]
        if driven != arm:  # the loop writes joint k's torque to motor k
            got = [model.joint(j).name for j in driven]
            order = ", ".join(joints)
            raise ModelFileError(where, f"expected one motor per arm joint, in order {order}; "
                                 f"the motors drive {', '.join(got)}")  # fmt: skip
        stiff = {float(model.jnt_stiffness[j]) for j in sensor}
        if len(stiff) != 1:
            raise ModelFileError("model", "the three sensor slides must share one stiffness")
        tool_body = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, TOOL_BODY))
        tool_site = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TOOL_SITE))
        env_body = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ENV_PREFIX + "surface"))
        env_j = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, ENV_PREFIX + "normal"))
        env_axis = np.zeros(3)
        if env_j >= 0:
            d = mujoco.MjData(model)
            mujoco.mj_kinematics(model, d)
            env_axis = d.xaxis[env_j].copy()
        names = []
        for dof in range(model.nv):
            names.append(model.joint(int(model.dof_jntid[dof])).name)
        return ArmLayout(
            arm_qpos=_contiguous([model.jnt_qposadr[j] for j in arm]),
            arm_dof=_contiguous([model.jnt_dofadr[j] for j in arm]),
            sensor_qpos=_contiguous([model.jnt_qposadr[j] for j in sensor]),
            sensor_dof=_contiguous([model.jnt_dofadr[j] for j in sensor]),
            sensor_stiffness_N_per_m=stiff.pop(),
            tool_body=tool_body,
            tool_site=tool_site,
            tool_mass_kg=float(model.body_subtreemass[tool_body]),
            env_body=env_body,
            env_qpos=int(model.jnt_qposadr[env_j]) if env_j >= 0 else -1,
            env_dof=int(model.jnt_dofadr[env_j]) if env_j >= 0 else -1,
            env_axis_world=env_axis,
            dof_names=tuple(names),
            force_joints=force_joints(model, len(arm), where),
            env_pairs=_env_pairs(model),
        )


#: The name prefix of the contact pairs the composition makes between the tool tip and a
#: contact-rendered surface's geoms.
CONTACT_PAIR_PREFIX = "ddarm_contact_"


def _env_pairs(model: mujoco.MjModel) -> tuple[int, ...]:
    return tuple(
        p for p in range(model.npair) if model.pair(p).name.startswith(CONTACT_PAIR_PREFIX)
    )


def _numeric(model: mujoco.MjModel, name: str) -> np.ndarray | None:
    """The data of the model's custom numeric ``name`` (a copy), or None without one."""
    i = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name))
    if i < 0:
        return None
    adr = int(model.numeric_adr[i])
    return np.array(model.numeric_data[adr : adr + int(model.numeric_size[i])], dtype=float)


def force_joints(model: mujoco.MjModel, n_arm: int, where: str = "model") -> int:
    """How many leading arm joints the Cartesian force drives: the arm file's
    :data:`FORCE_JOINTS_NUMERIC`, or all ``n_arm`` without one."""
    data = _numeric(model, FORCE_JOINTS_NUMERIC)
    if data is None:
        return n_arm
    n = float(data[0]) if len(data) == 1 else float("nan")
    if not (np.isfinite(n) and n == round(n) and 3 <= n <= n_arm):
        raise ModelFileError(where, (
            f"custom numeric {FORCE_JOINTS_NUMERIC!r} must be one whole number of joints in "
            f"[3, {n_arm}] (the leading joints the Cartesian force drives), got {data.tolist()}"
        ))  # fmt: skip
    held = n_arm - int(n)
    if held and (held, n_arm) != (3, 6):
        raise ModelFileError(where, (
            f"{FORCE_JOINTS_NUMERIC!r} = {int(n)} leaves {held} of {n_arm} joints to hold in "
            "joint space: the laws hold the wrist of a six-joint arm with the DD Arm II's "
            "structure (joints 4-6), or none"
        ))  # fmt: skip
    return int(n)


@dataclass(frozen=True)
class ArmStructure:
    """What a scenario's keys must fit in an arm file: the layout of the arm with its sensor
    (its joints, how many the Cartesian force drives), its default posture
    (:data:`POSTURE_NUMERIC`, or None) and its joints' ranges."""

    layout: ArmLayout
    posture: tuple[float, ...] | None
    ranges: tuple[tuple[float, float], ...]  # each arm joint's range (−inf, inf: unlimited)


def arm_structure(model_name: str) -> ArmStructure:
    """The :class:`ArmStructure` of the arm ``model_name`` (composed with its sensor),
    cached per file and modification time."""
    path = model_path(model_name)
    return _structure(str(path), path.stat().st_mtime_ns)


@lru_cache(maxsize=32)
def _structure(path: str, _mtime_ns: int) -> ArmStructure:
    try:
        model = arm_spec(path).compile()
    except ModelFileError:
        raise
    except Exception as exc:
        raise ModelFileError(path, str(exc)) from exc
    layout = ArmLayout.of(model)
    posture = arm_posture(model, layout.n_arm, path)
    ranges = tuple(
        (float(j.range[0]), float(j.range[1])) if j.limited[0] else (-np.inf, np.inf)
        for j in (model.joint(name) for name in arm_joints(model))
    )
    return ArmStructure(layout, tuple(posture) if posture is not None else None, ranges)


def arm_posture(model: mujoco.MjModel, n_arm: int, where: str = "model") -> np.ndarray | None:
    """The arm file's :data:`POSTURE_NUMERIC` (n_arm,), or None without one."""
    data = _numeric(model, POSTURE_NUMERIC)
    if data is not None and len(data) != n_arm:
        raise ModelFileError(where, (
            f"custom numeric {POSTURE_NUMERIC!r} needs {n_arm} angles, one per arm joint; got "
            f"{len(data)}"))  # fmt: skip
    return data


def arm_joints(model: mujoco.MjModel) -> tuple[str, ...]:
    """The arm's joints: j1, j2, … as far as the model has them."""
    names: list[str] = []
    while mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"j{len(names) + 1}") >= 0:
        names.append(f"j{len(names) + 1}")
    return tuple(names)


def _contiguous(addresses: list[int]) -> slice:
    a = [int(x) for x in addresses]
    if a != list(range(a[0], a[0] + len(a))):
        raise ModelFileError("model", f"expected consecutive joint addresses, got {a}")
    return slice(a[0], a[0] + len(a))


def arm_spec(model_name: str = "ddarm2") -> mujoco.MjSpec:
    """The arm ``model_name`` with its force sensor and tool composed onto its ``flange`` site
    (an arm file with sensor slides of its own is taken as it is)."""
    path = model_path(model_name)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:
        raise ModelFileError(str(path), str(exc)) from exc
    if spec.joint(SENSOR_JOINTS[0]) is not None:
        return spec
    flange = spec.site(FLANGE_SITE)
    if flange is None:
        raise ModelFileError(
            str(path),
            f"no site {FLANGE_SITE!r} to compose the force sensor onto (and no sensor slides "
            f"{', '.join(SENSOR_JOINTS)} of its own)",
        )
    sensor_path = paths.find("sensor", FORCE_SENSOR)
    try:
        sensor = mujoco.MjSpec.from_file(str(sensor_path))
    except Exception as exc:
        raise ModelFileError(str(sensor_path), str(exc)) from exc
    ours = {e.name for kind in (sensor.bodies, sensor.joints, sensor.geoms, sensor.sites)
            for e in kind if e.name and e.name != "world"}  # fmt: skip
    theirs = {e.name for kind in (spec.bodies, spec.joints, spec.geoms, spec.sites) for e in kind}
    if clash := sorted(ours & theirs):
        raise ModelFileError(str(path), (
            f"names the composed force sensor and tool use ({sensor_path.name}): "
            f"{', '.join(clash)}; rename them in the arm"))  # fmt: skip
    # attached under a prefix (MuJoCo warns that an empty one may not save), which its
    # bodies, joints, geoms and sites then drop: the sensor's names are the ones ddarm reads
    flange.attach_body(sensor.body(TOOL_BODY), _SENSOR_PREFIX, "")
    for kind in (spec.bodies, spec.joints, spec.geoms, spec.sites):
        for element in kind:
            if element.name.startswith(_SENSOR_PREFIX):
                element.name = element.name.removeprefix(_SENSOR_PREFIX)
    return spec


#: A joint's attributes whose numbers the composed file takes from its source as written.
_EXACT_JOINT_ATTRIBUTES = ("armature", "damping", "frictionloss", "stiffness", "range", "axis")

#: The prefix the sensor's parts are attached under (and then lose); its default classes keep
#: it (``force_sensor-sensor``).
_SENSOR_PREFIX = "force_sensor-"


def _flatten_frames(xml: str) -> str:
    """``xml`` with each ``<frame>`` (what attaching at a site writes) replaced by its children,
    the frame's placement composed into theirs: Pinocchio's MJCF reader skips frames. Nested
    frames go outermost first, a pass at a time."""

    root = ET.fromstring(xml)

    def floats(e: ET.Element, key: str, default: str) -> np.ndarray:
        return np.array([float(v) for v in e.get(key, default).split()])

    while True:
        parents = {child: parent for parent in root.iter() for child in parent}
        outer = [e for e in root.iter() if e.tag == "frame" and parents[e].tag != "frame"]
        if not outer:
            return ET.tostring(root, encoding="unicode")
        for frame in outer:
            if set(frame.attrib) - {"pos", "quat", "name"}:
                raise ModelFileError("composed arm", f"a frame with {sorted(frame.attrib)}")
            parent = parents[frame]
            at = list(parent).index(frame)
            fp, fq = floats(frame, "pos", "0 0 0"), floats(frame, "quat", "1 0 0 0")
            fq = fq / np.linalg.norm(fq)  # as MuJoCo reads a quat: normalized
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, fq)
            parent.remove(frame)
            for j, child in enumerate(list(frame)):
                cp, cq = floats(child, "pos", "0 0 0"), floats(child, "quat", "1 0 0 0")
                cq = cq / np.linalg.norm(cq)
                q = np.zeros(4)
                mujoco.mju_mulQuat(q, fq, cq)
                child.set("pos", " ".join(repr(float(v)) for v in fp + R.reshape(3, 3) @ cp))
                child.set("quat", " ".join(repr(float(v)) for v in q))
                parent.insert(at + j, child)


def _restore_precision(xml: str, sources: list[Path]) -> str:
    """``xml`` (MuJoCo's ``to_xml``, which writes six significant digits) with the numbers
    its sources gave, as they gave them: each named body's ``<inertial>`` whole, and the
    attributes a named joint, or a default class's joint, shares with its source. Pinocchio
    then reads the arm's own 4.970684 kg, not 4.97068."""

    def named(tree: ET.Element) -> dict[tuple[str, str], ET.Element]:
        out: dict[tuple[str, str], ET.Element] = {}
        for e in tree.iter():
            if e.tag in ("body", "joint") and e.get("name"):
                out.setdefault((e.tag, e.get("name", "")), e)
            elif e.tag == "default" and e.get("class"):
                for j in e.findall("joint"):
                    out.setdefault(("class", e.get("class", "")), j)
        return out

    raw: dict[tuple[str, str], ET.Element] = {}
    for source in sources:
        try:
            raw = {**named(ET.parse(source).getroot()), **raw}
        except (OSError, ET.ParseError):
            continue  # an include or an unreadable part: its numbers stay MuJoCo's
    root = ET.fromstring(xml)

    def restore(element: ET.Element, original: ET.Element | None) -> None:
        for attr in _EXACT_JOINT_ATTRIBUTES:
            if original is not None and attr in element.attrib and attr in original.attrib:
                element.set(attr, original.get(attr, ""))

    for key, element in named(root).items():
        if key[0] == "body":
            written = raw.get(key)
            inertial = element.find("inertial")
            original = written.find("inertial") if written is not None else None
            if inertial is not None and original is not None:
                inertial.attrib = dict(original.attrib)
        elif key[0] == "joint":
            restore(element, raw.get(key))
    for default in root.iter("default"):  # class names gain the sensor's prefix when attached
        name = default.get("class", "").removeprefix(_SENSOR_PREFIX)
        for joint in default.findall("joint"):
            restore(joint, raw.get(("class", name)))
    return ET.tostring(root, encoding="unicode")


def composed_arm_file(model_name: str = "ddarm2") -> Path:
    """The composed arm (:func:`arm_spec`) as an MJCF file, for Pinocchio, which reads files:
    its frames folded into their children (:func:`_flatten_frames`), its numbers as the arm
    and sensor files wrote them (:func:`_restore_precision`), asset folders absolute. Written
    once per content into a folder of this user's under the temporary one (named by its
    SHA-256, replaced atomically, so that processes share it)."""
    path = model_path(model_name)
    spec = arm_spec(model_name)
    for attr in ("meshdir", "texturedir"):  # relative to the arm's folder, not the cache's
        folder = getattr(spec, attr)
        if folder and not Path(folder).is_absolute():
            setattr(spec, attr, str((path.parent / folder).resolve()))
    sources = [path, paths.find("sensor", FORCE_SENSOR)]
    xml = _restore_precision(_flatten_frames(spec.to_xml()), sources)
    digest = hashlib.sha256(xml.encode()).hexdigest()[:16]
    user = str(os.getuid()) if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    folder = Path(tempfile.gettempdir()) / f"ddarm-models-{user}"
    target = folder / f"{path.stem}-{digest}.xml"
    if target.is_file():
        return target
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".xml")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(xml)
            os.chmod(tmp, 0o644)
            os.replace(tmp, target)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
    except OSError as exc:
        if not target.is_file():  # another process may have written it meanwhile
            raise ModelFileError(
                str(path), f"cannot write its composed model to {folder}: {exc}"
            ) from None
    return target


def compose_model(
    model_name: str = "ddarm2",
    environment: EnvironmentSpec | None = None,
    *,
    timestep_s: float | None = None,
    integrator: str = "implicitfast",
    torque_scale: float = 1.0,
    z_joint_damping_Ns_per_m: float | None = None,
    sensor_damping_Ns_per_m: float | None = None,
    sensor_stiffness_N_per_m: float | None = None,
    tool: ToolSpec | None = None,
) -> mujoco.MjModel:
    """Compile the arm ``model_name`` with ``environment`` attached and ``tool`` on its force
    sensor (:func:`mount_tool`; None: the sphere tip).

    ``z_joint_damping_Ns_per_m`` is the z joint's (j3's) passive viscous damping and
    ``sensor_damping_Ns_per_m`` the force sensor's c2 on each of its three slides, and
    ``sensor_stiffness_N_per_m`` their k2 (a soft cover on the sensor, §8.3); ``None`` keeps
    the model file's. The sensor reads its slides' deflection times their stiffness, so a
    softer k2 is read at its own value.

    ``timestep_s`` is the physics step [s]; ``None`` takes the environment file's recommended
    step (1/3000 s in free space). ``torque_scale`` is the fraction of the commanded torque the
    motors deliver (1 for ideal motors); it becomes the actuators' gain. Auto-reset on
    instability is disabled so that a diverging run is reported, not silently restarted.
    """
    environment = environment or EnvironmentSpec()
    path = model_path(model_name)
    env = envs.environment(environment.name) if environment.name != envs.NONE else None
    spec = arm_spec(model_name)
    tool_diameter_m = mount_tool(spec, tool or ToolSpec())
    for names, attr, value in (
        (("j3",), "damping", z_joint_damping_Ns_per_m),
        (SENSOR_JOINTS, "damping", sensor_damping_Ns_per_m),
        (SENSOR_JOINTS, "stiffness", sensor_stiffness_N_per_m),
    ):
        if value is not None:
            for name in names:
                joint = spec.joint(name)
                if joint is None:
                    raise ModelFileError(str(path), f"no joint {name!r} to set the {attr} of")
                if joint.type != mujoco.mjtJoint.mjJNT_SLIDE:  # N·s/m, N/m: a slide's units
                    raise ModelFileError(
                        str(path), f"joint {name!r} is not a slide: its {attr} is not in N or m"
                    )
                old = getattr(joint, attr)
                setattr(joint, attr, [value] + [0.0] * (len(old) - 1))
    if env is not None and env.path is not None:
        env_path = env.path
        try:
            env_spec = mujoco.MjSpec.from_file(str(env_path))
        except Exception as exc:
            raise ModelFileError(str(env_path), str(exc)) from exc
        surface = env_spec.body("surface")
        _warn_depth_dependent(env_spec, env_path)
        if env.contact:
            touched = _shape_contact_surface(env_spec, environment, env_path, env, tool_diameter_m)
        else:
            joint = env_spec.joint("normal")
            if environment.stiffness_N_per_m is not None:
                joint.stiffness = [environment.stiffness_N_per_m] + [0.0] * (
                    len(joint.stiffness) - 1
                )
            if environment.damping_Ns_per_m is not None:
                joint.damping = [environment.damping_Ns_per_m] + [0.0] * (len(joint.damping) - 1)
            if environment.mass_kg is not None:
                env_spec.body("surface").mass = environment.mass_kg
        frame = spec.worldbody.add_frame()
        frame.attach_body(surface, ENV_PREFIX, "")
        if env.contact:
            friction = (
                environment.friction if environment.friction is not None
                else env.default("friction")
            )  # fmt: skip
            _add_contact_pairs(spec, touched, friction, environment.condim)
    integrators = {
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        "Euler": mujoco.mjtIntegrator.mjINT_EULER,
        "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    }
    if integrator not in integrators:
        raise UnknownNameError("integrator", integrator, integrators)
    try:
        model = spec.compile()
    except Exception as exc:
        raise ModelFileError(str(path), str(exc)) from exc
    if env is not None and env.contact:
        layout = ArmLayout.of(model)
        contact.calibrate(
            model, list(layout.env_pairs), layout.tool_body,
            _or(environment.stiffness_N_per_m, env.default("stiffness_N_per_m")),
            _or(environment.damping_Ns_per_m, env.default("damping_Ns_per_m")),
        )  # fmt: skip
    if timestep_s is None:
        timestep_s = env.timestep_s if env is not None else envs.FREE_SPACE_TIMESTEP_S
    model.opt.timestep = timestep_s
    model.opt.integrator = integrators[integrator]
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    model.actuator_gainprm[:, 0] = torque_scale
    return model


def _warn_depth_dependent(env_spec: mujoco.MjSpec, path: Path) -> None:
    """Warn of the contacts in an environment file whose ``solimp`` makes their stiffness
    depend on depth: a mounted surface's touched geoms, and any pair of the file's own (a
    contact-rendered surface's touched geoms are ddarm's pairs, calibrated: their own solimp
    is not used)."""
    surface = env_spec.body("surface")
    fixed = surface is not None and not list(surface.joints)
    parts = [] if fixed or surface is None else [
        (f"geom {g.name or '(unnamed)'!r}", g.solimp) for g in surface.geoms if g.conaffinity
    ]  # fmt: skip
    parts += [(f"pair {p.name or '(unnamed)'!r}", p.solimp) for p in env_spec.pairs]
    for what, solimp in parts:
        solimp = np.array(solimp, dtype=float)
        if contact.depth_dependent(solimp):
            warnings.warn(
                f"{path}: {what} has solimp {' '.join(f'{v:g}' for v in solimp)}: its impedance "
                f"runs from {solimp[0]:g} to {solimp[1]:g} over {solimp[2]:g} m of depth, so the "
                "stiffness a force controller meets depends on how far it presses "
                "(docs/guide/contact.md); set d_min = d_max for one stiffness",
                envs.DepthDependentStiffnessWarning,
                stacklevel=4,
            )


def _or(value: float | None, default: float) -> float:
    return default if value is None else value


def _shape_contact_surface(
    env_spec: mujoco.MjSpec,
    environment: EnvironmentSpec,
    path: Path,
    info: envs.EnvironmentInfo,
    tool_diameter_m: float,
) -> list[str]:
    """Apply the scenario's shape keys to a contact-rendered surface (tilt about world y,
    the cylinder's radius, a hole fixture's geometry); returns the names of the geoms the tool
    touches, whose own collisions are switched off (the composition's pairs render them)."""
    surface = env_spec.body("surface")
    if info.fixture == fixtures.CHAMFERED_HOLE:
        _build_hole(surface, environment, path, info, tool_diameter_m)
    if environment.tilt_deg:
        half = np.radians(environment.tilt_deg) / 2
        turn = np.array([np.cos(half), 0.0, np.sin(half), 0.0])
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, turn, np.array(surface.quat, dtype=float))
        surface.quat = q
    if environment.radius_m is not None:
        geom = next((g for g in surface.geoms if g.name == "surface"), None)
        if geom is None or geom.type != mujoco.mjtGeom.mjGEOM_CYLINDER:
            raise ModelFileError(str(path), (
                "plant.environment_params.radius_m sets the radius of the surface's cylinder "
                "geom named 'surface'; this environment has none"))  # fmt: skip
        # the body's origin stays on the cylinder's top line: its axis moves down with R
        geom.size = [environment.radius_m, geom.size[1], geom.size[2]]
        geom.pos = [geom.pos[0], geom.pos[1], -environment.radius_m]
    touched = []
    for geom in surface.geoms:
        if geom.conaffinity:
            if not geom.name:
                raise ModelFileError(str(path), (
                    "each geom the tool touches on a contact-rendered surface needs a name "
                    "(ddarm makes a contact pair of it with the tool tip)"))  # fmt: skip
            touched.append(geom.name)
            geom.contype, geom.conaffinity = 0, 0
    return touched


def _build_hole(
    surface: mujoco.MjsBody,
    environment: EnvironmentSpec,
    path: Path,
    info: envs.EnvironmentInfo,
    tool_diameter_m: float,
) -> None:
    """Build a chamfered hole on ``surface`` for a tool ``tool_diameter_m`` across, with the
    scenario's keys over the file's defaults, and put the file's floor at the hole's depth."""

    def value(key: str) -> float:
        return _or(getattr(environment, key), info.default(key))

    try:
        hole = fixtures.Hole(
            tool_diameter_m + value("clearance_m"), value("hole_depth_m"),
            value("chamfer_width_m"), value("chamfer_angle_deg"),
        )  # fmt: skip
    except ValueError as exc:
        raise ModelFileError(str(path), str(exc)) from None
    floor = next((g for g in surface.geoms if g.name == fixtures.FLOOR), None)
    if floor is None:
        raise ModelFileError(str(path), (
            f"a hole fixture needs its floor: a box geom named {fixtures.FLOOR!r} on the surface "
            "body"))  # fmt: skip
    floor.pos = [floor.pos[0], floor.pos[1], -hole.depth_m - floor.size[2]]
    fixtures.build_hole(surface, hole)


def mount_tool(spec: mujoco.MjSpec, tool: ToolSpec) -> float:
    """Put ``tool`` on the composed force sensor of ``spec``: the tool file's geoms and sites
    replace the sensor file's tip and shaft, on the same body (its mass and inertia stay the
    sensor file's, so the sensor's dynamics and the contact's calibrated mass do not change).
    A cylinder's size takes ``tool.diameter_m`` and ``length_m``, its end face staying at the
    tool-tip site. Returns the colliding geom's diameter [m] (a hole fixture is bored to it)."""
    body = spec.body(TOOL_BODY)
    tip = spec.geom(TOOL_TIP_GEOM)
    if tool.name == SPHERE_TIP:
        if tool.diameter_m is not None or tool.length_m is not None:
            raise InputError(
                "plant.tool_params: the sphere tip takes no diameter_m or length_m (a tool "
                'file\'s cylinder does: plant.tool = "peg")'
            )
        return 2.0 * float(tip.size[0]) if tip is not None else 0.0
    path = paths.find("tool", tool.name)
    try:
        tool_spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:
        raise ModelFileError(str(path), str(exc)) from exc
    source = tool_spec.body(TOOL_BODY)
    geoms = list(source.geoms) if source is not None else []
    sites = list(source.sites) if source is not None else []
    if not any(g.name == TOOL_TIP_GEOM for g in geoms) or not any(
        s.name == TOOL_SITE for s in sites
    ):
        raise ModelFileError(str(path), (
            f"a tool file needs a body named {TOOL_BODY!r} with a geom and a site named "
            f"{TOOL_TIP_GEOM!r} (the one that collides, the point the laws control)"))  # fmt: skip
    for element in [*body.geoms, *body.sites]:
        spec.delete(element)
    diameter = 0.0
    for g in geoms:
        size, pos = np.array(g.size, dtype=float), np.array(g.pos, dtype=float)
        if g.name == TOOL_TIP_GEOM and g.type == mujoco.mjtGeom.mjGEOM_CYLINDER:
            end_z = pos[2] - size[1]  # the end face's centre, kept where the file put it
            if tool.diameter_m is not None:
                size[0] = tool.diameter_m / 2
            if tool.length_m is not None:
                size[1] = tool.length_m / 2
                pos[2] = end_z + size[1]
        elif g.name == TOOL_TIP_GEOM and (tool.diameter_m is not None or tool.length_m is not None):
            raise ModelFileError(str(path), (
                "plant.tool_params sets the size of a cylinder; this tool's geom "
                f"{TOOL_TIP_GEOM!r} is not one"))  # fmt: skip
        if g.name == TOOL_TIP_GEOM:
            diameter = 2.0 * float(size[0])
        body.add_geom(
            name=g.name, type=g.type, size=list(size), pos=list(pos), quat=list(g.quat),
            fromto=list(g.fromto), contype=g.contype, conaffinity=g.conaffinity, condim=g.condim,
            rgba=list(g.rgba), friction=list(g.friction), solref=list(g.solref),
            solimp=list(g.solimp),
        )  # fmt: skip
    for site in sites:
        body.add_site(name=site.name, pos=list(site.pos), quat=list(site.quat),
                      size=list(site.size))  # fmt: skip
    return diameter


def _add_contact_pairs(
    spec: mujoco.MjSpec, touched: list[str], friction: float, condim: int
) -> None:
    """One explicit contact pair of the tool tip with each touched geom (composed under the
    environment prefix), with Coulomb μ ``friction``; solref and solimp are set once the
    model is compiled (:func:`ddarm.plant.contact.calibrate`). The elliptic cone and
    ``impratio``: :mod:`ddarm.plant.contact`."""
    torsion = friction * contact.TORSION_LENGTH_M
    for name in touched:
        spec.add_pair(
            name=CONTACT_PAIR_PREFIX + name, geomname1=TOOL_TIP_GEOM, geomname2=ENV_PREFIX + name,
            condim=condim, friction=[friction, friction, torsion, torsion, torsion],
        )  # fmt: skip
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = contact.IMPRATIO
