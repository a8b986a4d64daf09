"""The `Scenario`: one validated, immutable description of a task, read by every component."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from components.robot_model import ROBOT_SPECS, ExtraFrame, RobotSpec
from components.scenario.errors import ScenarioError
from components.scenario.faults import Faults
from components.scenario.geometry import matrix_tuple
from components.scenario.objects import Obstacle, Part, Tag, TagPlacement, Tool
from components.scenario.settings import CameraSettings, RobotSettings, Timing
from components.scenario.task import BoxFlipTask, DeburringTask, Task


@dataclass(frozen=True)
class Scenario:
    """A task and its world: robot, task objects, obstacles, camera, timing and faults.

    Attributes:
        name: Scenario name.
        description: Free text.
        source: The file it was loaded from (as given).
        robot: The robot, its start pose and named postures.
        timing: Physics step and control rate.
        camera: The head camera.
        task: What the robot does, with the objects only that task has (`tool` and `part`
            of a deburring task are also properties of the scenario).
        obstacles: Static boxes (the part's stand, ...).
        faults: Fault ranges, sampled per seed by the simulator.
    """

    name: str
    description: str
    source: str
    robot: RobotSettings
    timing: Timing
    camera: CameraSettings
    task: Task
    obstacles: tuple[Obstacle, ...]
    faults: Faults

    @property
    def tool(self) -> Tool:
        """The held tool of a deburring task. Raises ScenarioError for another task."""
        return self.deburring.tool

    @property
    def part(self) -> Part:
        """The part of a deburring task. Raises ScenarioError for another task."""
        return self.deburring.part

    @property
    def deburring(self) -> DeburringTask:
        """The deburring task. Raises ScenarioError if the scenario is another task."""
        if not isinstance(self.task, DeburringTask):
            raise ScenarioError(self.source, "task.kind", f"deburring, got {self.task.kind!r}")
        return self.task

    def T_holder_tip(self) -> npt.NDArray[np.float64]:
        """Nominal tool-tip frame in the holder frame, 4x4."""
        return self.tool.pose_in_holder.matrix() @ self.tool.bit.T_tool_tip()

    def robot_spec(self) -> RobotSpec:
        """The robot with the nominal tool frames added on the holder frame.

        Frames added (deburring): ``<tool>`` (the tool frame), ``<tool>_tip`` (the bit's end,
        z along the bit) and ``<tool>_tag_<id>`` for every tag on the tool. Planner, controller
        and simulator all build the robot from this one spec.
        """
        make_spec = ROBOT_SPECS[self.robot.model]
        if not isinstance(self.task, DeburringTask):
            return make_spec()
        T_holder_tool = self.tool.pose_in_holder.matrix()
        holder = self.tool.holder_frame
        frames = [
            ExtraFrame(self.tool.name, holder, matrix_tuple(T_holder_tool)),
            ExtraFrame(self.tool.tip_frame, holder, matrix_tuple(self.T_holder_tip())),
        ]
        frames += [
            ExtraFrame(
                f"{self.tool.name}_tag_{tag.id}",
                holder,
                matrix_tuple(T_holder_tool @ tag.pose.matrix()),
            )
            for tag in self.tool.tags
        ]
        return make_spec(extra_frames=tuple(frames))

    def tagged_objects(self) -> tuple[tuple[str, tuple[Tag, ...]], ...]:
        """(object name, its tags) for every object that carries tags: the task's, then the
        robot's tagged links (named after the link)."""
        links = tuple((t.link, t.tags) for t in self.robot.tagged_links)
        if isinstance(self.task, DeburringTask):
            return ((self.part.name, self.part.tags), (self.tool.name, self.tool.tags), *links)
        assert isinstance(self.task, BoxFlipTask)
        return ((self.task.surface.name, self.task.surface.tags),
                (self.task.box.name, self.task.box.tags), *links)  # fmt: skip

    def tag_map(self) -> dict[int, TagPlacement]:
        """Every tag of the scenario: id -> object, size and pose on the object."""
        return {
            tag.id: TagPlacement(tag.id, name, tag.size_m, matrix_tuple(tag.pose.matrix()))
            for name, tags in self.tagged_objects()
            for tag in tags
        }
