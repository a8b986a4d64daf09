"""The pinocchio model of a robot, built once from a `RobotSpec` and shared by every component."""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.robot_model.paths import RobotModelError, description_file, package_root
from components.robot_model.robot_spec import RobotSpec
from components.robot_model.urdf_sanitize import sanitize_urdf

_ROOT_JOINTS: Final = {
    "planar": pin.JointModelPlanar,
    "free_flyer": pin.JointModelFreeFlyer,
}


class UnknownFrame(RobotModelError):
    """A frame or joint name that the robot model does not have."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        super().__init__(f"frame {name!r} not in model; available: {sorted(available)}")
        self.name = name


@dataclass(frozen=True)
class RobotModel:
    """A built robot: pinocchio kinematics plus collision geometry, read-only after build.

    Configuration layout: the root joint first (planar: x, y, cos yaw, sin yaw; free-flyer:
    xyz + quaternion xyzw), then the actuated joints in the order of the model. Velocity
    layout: root velocity in the root frame (planar: vx, vy, wz) then joint velocities.

    Attributes:
        spec: What was built.
        urdf_text: The sanitised URDF (also what the simulator loads).
        model: Pinocchio model.
        collision_model: Pinocchio geometry model of the collision shapes.
        actuated_q_index: Index in q of each actuated joint, in spec order.
        actuated_v_index: Index in v of each actuated joint, in spec order.
    """

    spec: RobotSpec
    urdf_text: str
    model: pin.Model
    collision_model: pin.GeometryModel
    actuated_q_index: tuple[int, ...]
    actuated_v_index: tuple[int, ...]

    @property
    def root_nq(self) -> int:
        return {"planar": 4, "free_flyer": 7, "fixed": 0}[self.spec.base]

    @property
    def root_nv(self) -> int:
        return {"planar": 3, "free_flyer": 6, "fixed": 0}[self.spec.base]

    def frame_id(self, name: str) -> int:
        """Index of a frame. Raises UnknownFrame if absent."""
        if not self.model.existFrame(name):
            raise UnknownFrame(name, (f.name for f in self.model.frames))
        return int(self.model.getFrameId(name))

    def neutral(self) -> npt.NDArray[np.float64]:
        return np.asarray(pin.neutral(self.model), dtype=np.float64)  # (nq,)

    def compose_q(self, root: npt.ArrayLike, joints: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Configuration from the root pose and actuated joint positions (spec order).

        Args:
            root: planar: (x_m, y_m, yaw_rad); free-flyer: (x, y, z, qx, qy, qz, qw).
            joints: Actuated joint positions, in `spec.actuated_joints` order.
        """
        q = self.neutral()
        root = np.asarray(root, dtype=np.float64)
        if self.spec.base == "planar":
            q[:4] = (root[0], root[1], np.cos(root[2]), np.sin(root[2]))
        elif self.spec.base == "free_flyer":
            q[:7] = root
        q[list(self.actuated_q_index)] = np.asarray(joints, dtype=np.float64)
        return q

    def split_q(self, q: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Inverse of `compose_q`: (root, actuated joint positions)."""
        q = np.asarray(q, dtype=np.float64)
        if self.spec.base == "planar":
            root = np.array([q[0], q[1], np.arctan2(q[3], q[2])])
        else:
            root = q[: self.root_nq].copy()
        return root, q[list(self.actuated_q_index)].copy()


def _add_extra_frames(model: pin.Model, spec: RobotSpec) -> None:
    for extra in spec.extra_frames:
        if not model.existFrame(extra.parent_frame):
            raise UnknownFrame(extra.parent_frame, (f.name for f in model.frames))
        parent_id = model.getFrameId(extra.parent_frame)
        parent = model.frames[parent_id]
        placement = parent.placement * pin.SE3(extra.matrix())
        model.addFrame(
            pin.Frame(extra.name, parent.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
        )


def build_robot_model(spec: RobotSpec) -> RobotModel:
    """Build the robot of `spec` from example-robot-data.

    Raises:
        RobotModelError: If the URDF is missing, or a named joint or frame does not exist.
    """
    urdf_text = sanitize_urdf(
        description_file(spec.urdf).read_text(), fixed_joints=spec.fixed_joints
    )
    if spec.base == "fixed":
        model = pin.buildModelFromXML(urdf_text)
    else:
        model = pin.buildModelFromXML(urdf_text, _ROOT_JOINTS[spec.base]())
    collision_model = pin.buildGeomFromUrdfString(
        model, urdf_text, pin.GeometryType.COLLISION, package_dirs=[str(package_root())]
    )
    _add_extra_frames(model, spec)
    q_index, v_index = [], []
    for joint in spec.actuated_joints:
        if not model.existJointName(joint):
            raise UnknownFrame(joint, model.names)
        jid = model.getJointId(joint)
        q_index.append(model.joints[jid].idx_q)
        v_index.append(model.joints[jid].idx_v)
    if model.nv - (3 if spec.base == "planar" else 6 if spec.base == "free_flyer" else 0) != len(
        v_index
    ):
        unlisted = [n for n in model.names[1:] if n not in spec.actuated_joints]
        raise RobotModelError(
            f"{spec.name}: joints neither actuated nor fixed in the spec: {unlisted}"
        )
    return RobotModel(spec, urdf_text, model, collision_model, tuple(q_index), tuple(v_index))


def srdf_path(robot: RobotModel) -> Path:
    """The robot's SRDF file.

    Raises:
        RobotModelError: If the robot's spec names no SRDF, or the file is missing.
    """
    if robot.spec.srdf is None:
        raise RobotModelError(f"{robot.spec.name} has no SRDF")
    return description_file(robot.spec.srdf)


def reference_configuration(robot: RobotModel, name: str) -> npt.NDArray[np.float64]:
    """(nq,) a named posture of the robot's SRDF (``half_sitting`` for Talos), root included.

    Raises:
        RobotModelError: If the robot has no SRDF or its SRDF has no posture of that name.
    """
    model = pin.Model(robot.model)
    pin.loadReferenceConfigurations(model, str(srdf_path(robot)), False)
    names = sorted(str(entry.key()) for entry in model.referenceConfigurations)
    if name not in names:
        raise RobotModelError(f"no posture {name!r} in {robot.spec.srdf}; it has {names}")
    return np.array(model.referenceConfigurations[name], dtype=np.float64)


@functools.cache
def reference_posture(spec: RobotSpec, name: str) -> tuple[float, ...]:
    """The actuated joints of `reference_configuration`, in spec order (cached per spec).

    Raises:
        RobotModelError: As `reference_configuration`.
    """
    robot = build_robot_model(spec)
    q = reference_configuration(robot, name)
    return tuple(float(q[i]) for i in robot.actuated_q_index)


@functools.cache
def link_names(spec: RobotSpec) -> frozenset[str]:
    """The links of the spec's URDF (cached per spec: no model is built).

    Raises:
        RobotModelError: As `description_file`.
    """
    root = ET.fromstring(description_file(spec.urdf).read_text())
    return frozenset(str(link.get("name")) for link in root.iter("link"))
