"""What the edge task of a plan part relates, per scenario task, and how vision measures it.

The synthesis table (`synthesis.py`) says WHICH edge task a part has (gripper in handle, or
held object in surface); this module says, for the scenario at hand, which robot frame and
which target that is, and how its value is read off an image (`measurement.py`):

* deburring (Tiago): the drill tip in a hole of the part; both tool and part carry tags.
* box flip (Talos): the grasp frame ``gripper_<side>_grasp`` in a handle of the box (the box
  seen, and the gripper seen by the tags on its base link when the scenario has them, else
  through the camera's kinematic chain); the held box in the table (both seen). The held box
  is a frame of the controller's robot model per (gripper, handle):
  ``held_<box>_<handle>_by_<side>``, at the planned grasp (grasp frame on the handle frame).
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt

from bus_schemas import PlanPart
from components.controller.errors import InvalidControllerConfig
from components.controller.measurement import RelativePoseMeasurement, inverse_transform
from components.controller.synthesis import GRIPPER_IN_HANDLE, OBJECT_IN_SURFACE, PartFrames
from components.robot_model import ExtraFrame
from components.robot_model.talos_grasp import (
    TALOS_GRIPPERS,
    grasp_frame_name,
    talos_grasp_frames,
)
from components.scenario import Scenario
from components.scenario.geometry import matrix_tuple
from components.scenario.task import BoxFlipTask

FloatArray = npt.NDArray[np.float64]


class EdgeTarget(NamedTuple):
    """The edge task of one part.

    Attributes:
        frames: For the synthesis (the task's robot frame and its world-fixed target).
        measurement: How its value is read off an image.
        image_set: Index in `EdgeTargets.image_sets` of the objects it needs in one image.
        robot_frame: The robot frame whose camera pose the kinematics gives (None: both
            sides are seen objects).
        key: What makes two parts' controllers the same (with the kind and open loop).
    """

    frames: PartFrames
    measurement: RelativePoseMeasurement
    image_set: int
    robot_frame: str | None
    key: tuple[object, ...]


class EdgeTargets(Protocol):
    """The scenario task's edge targets (see the module docstring)."""

    # read-only: the implementations' narrower inferred tuple types then satisfy them
    @property
    def image_sets(self) -> tuple[tuple[str, ...], ...]:
        """Objects seen together, tracked per image."""
        ...

    @property
    def seen_phrases(self) -> tuple[str, ...]:
        """Per image set, for the measurement events."""
        ...

    @property
    def acts_grippers(self) -> bool:
        """Grasps are made by closing a gripper (`controller/gripper`)."""
        ...

    def target(self, role: str, part: PlanPart, T_world_object: FloatArray | None) -> EdgeTarget:
        """The edge target of a part whose edge task is `role`.

        Args:
            role: `GRIPPER_IN_HANDLE` or `OBJECT_IN_SURFACE`.
            part: The plan's part (gripper, handle, object, surface names).
            T_world_object: Planned pose of the object while it lies still during the part
                (gripper-in-handle parts of a movable object); None for a fixed part.

        Raises:
            InvalidControllerConfig: If the part names a handle or gripper the scenario lacks.
        """
        ...


def _rows(T: FloatArray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(r) for r in T.tolist())


class DeburringTargets:
    """Tiago: the drill tip in a hole of the part (no object-in-surface task)."""

    acts_grippers = False

    def __init__(self, scenario: Scenario) -> None:
        tool, part = scenario.tool, scenario.part
        self.tip_frame = tool.tip_frame
        self._T_tool_tip = tool.bit.T_tool_tip()
        self._tool, self._part = tool.name, part.name
        self.image_sets = ((tool.name, part.name),)
        self.seen_phrases = ("tool and part together in one image",)
        self._holes = {
            f"{part.name}/{h.name}": (h.T_part_hole(), part.T_world_hole(h.name))
            for h in part.holes
        }

    def target(self, role: str, part: PlanPart, T_world_object: FloatArray | None) -> EdgeTarget:
        del T_world_object  # the part stands still
        hole = self._holes.get(part.handle)
        if role != GRIPPER_IN_HANDLE or hole is None:
            raise InvalidControllerConfig(
                f"handle {part.handle!r} is not a hole of the part; holes: {sorted(self._holes)}"
            )
        T_part_hole, T_world_hole = hole
        return EdgeTarget(
            frames=PartFrames(gripper_frame=self.tip_frame, T_world_handle=_rows(T_world_hole)),
            measurement=RelativePoseMeasurement(
                self._part, T_part_hole, self._tool, self._T_tool_tip
            ),
            image_set=0,
            robot_frame=None,
            key=(part.handle,),
        )


def held_frame_name(box: str, handle: str, side: str) -> str:
    """The robot frame of `box` held by gripper `side` by its handle `handle`."""
    return f"held_{box}_{handle}_by_{side}"


def gripper_side(gripper: str) -> str:
    """``left`` from ``left``, ``gripper_left_grasp`` or ``gripper_left_base_link``."""
    for side in TALOS_GRIPPERS:
        if gripper in (side, grasp_frame_name(side), f"gripper_{side}_base_link"):
            return side
    raise InvalidControllerConfig(f"gripper {gripper!r} is not one of {list(TALOS_GRIPPERS)}")


class BoxFlipTargets:
    """Talos: a gripper on a handle of the box, the held box on the table."""

    acts_grippers = True

    def __init__(self, scenario: Scenario) -> None:
        task = scenario.task
        if not isinstance(task, BoxFlipTask):
            raise InvalidControllerConfig(f"not a box-flip scenario: {task.kind}")
        self.box, self.surface = task.box, task.surface
        tagged = {t.link for t in scenario.robot.tagged_links}
        # the grippers seen by their own tags: (base link, grasp frame on it), per side
        self._seen_grippers = {
            gripper_side(g.name): (g.parent_frame, g.matrix())
            for g in talos_grasp_frames()
            if g.parent_frame in tagged
        }
        links = [link for link, _ in self._seen_grippers.values()]
        self.image_sets = (
            (self.box.name,),
            (self.box.name, self.surface.name),
            *((link, self.box.name) for link in links),
        )
        self.seen_phrases = (
            f"{self.box.name} in one image",
            f"{self.box.name} and {self.surface.name} together in one image",
            *(f"{link} and {self.box.name} together in one image" for link in links),
        )
        self._T_box_handle = {h.name: h.pose.matrix() for h in self.box.handles}
        self.T_world_box_start = self.box.pose.matrix()
        self.T_world_surface = self.surface.pose.matrix()

    def extra_frames(self) -> tuple[ExtraFrame, ...]:
        """The held-box frames, on each gripper's base link (what the place task moves)."""
        frames = []
        for grasp in talos_grasp_frames():  # grasp frames on the gripper base links
            side = gripper_side(grasp.name)
            for handle, T_box_handle in self._T_box_handle.items():
                T_link_box = grasp.matrix() @ inverse_transform(T_box_handle)
                frames.append(
                    ExtraFrame(
                        held_frame_name(self.box.name, handle, side),
                        grasp.parent_frame,
                        matrix_tuple(T_link_box),
                    )
                )
        return tuple(frames)

    def T_box_handle(self, handle: str) -> FloatArray:
        """Pose of a handle (``left`` or ``box/left``) in the box frame.

        Raises:
            InvalidControllerConfig: If the box has no such handle.
        """
        name = handle.removeprefix(f"{self.box.name}/")
        T = self._T_box_handle.get(name)
        if T is None:
            raise InvalidControllerConfig(
                f"handle {handle!r} is not a handle of {self.box.name}; handles: "
                f"{sorted(self._T_box_handle)}"
            )
        return T

    def target(self, role: str, part: PlanPart, T_world_object: FloatArray | None) -> EdgeTarget:
        side = gripper_side(part.gripper)
        handle = part.handle.removeprefix(f"{self.box.name}/")
        T_box_handle = self.T_box_handle(handle)
        if role == GRIPPER_IN_HANDLE:
            T_world_box = self.T_world_box_start if T_world_object is None else T_world_object
            T_world_handle = T_world_box @ T_box_handle
            frames = PartFrames(
                gripper_frame=grasp_frame_name(side), T_world_handle=_rows(T_world_handle)
            )
            key = (side, handle, _rows(T_world_handle))
            seen = self._seen_grippers.get(side)
            if seen is None:  # no tags on this gripper: through the kinematics from the camera
                return EdgeTarget(
                    frames=frames,
                    measurement=RelativePoseMeasurement(self.box.name, T_box_handle),
                    image_set=0,
                    robot_frame=grasp_frame_name(side),
                    key=key,
                )
            link, T_link_grasp = seen
            return EdgeTarget(
                frames=frames,
                measurement=RelativePoseMeasurement(
                    self.box.name, T_box_handle, link, T_link_grasp
                ),
                image_set=self.image_sets.index((link, self.box.name)),
                robot_frame=None,
                key=key,
            )
        if role != OBJECT_IN_SURFACE:
            raise InvalidControllerConfig(f"no edge target for the role {role!r}")
        frame = held_frame_name(self.box.name, handle, side)
        return EdgeTarget(
            frames=PartFrames(object_frame=frame, T_world_surface=_rows(self.T_world_surface)),
            measurement=RelativePoseMeasurement(
                self.surface.name, np.eye(4), self.box.name, np.eye(4)
            ),
            image_set=1,
            robot_frame=None,
            key=(side, handle),
        )


def edge_targets(scenario: Scenario) -> DeburringTargets | BoxFlipTargets:
    """The edge targets of the scenario's task."""
    if isinstance(scenario.task, BoxFlipTask):
        return BoxFlipTargets(scenario)
    return DeburringTargets(scenario)
